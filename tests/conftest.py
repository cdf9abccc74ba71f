"""How the suite is spread over pytest-xdist's workers (``-n auto --dist loadgroup`` in pyproject's addopts).

A test runs on the worker of its ``xdist_group``: a test that names none is given its module's, so
a module's fixtures (the docs build, the tiny reproduction, a warm cache) and the structures its
tests compile are made once, in one process. A module may split itself into smaller groups
(``tests/test_bit_identity.py`` groups each case with the tests that read the same simulation).
The groups of the modules that take longest are queued first, so that the workers finish
together; the rest keep the collection's order. A test another module puts in one of :data:`SHARED`'s
groups (``tests/test_bit_identity.py``'s systems that the reproduction and the notebooks build too) runs
first in that group, so that the group's modules find its compiled loops on disk. In one process
(``-n 0``) the marks do nothing and the order is the same.
"""

from __future__ import annotations

import pytest

# the modules whose work is longest (their durations with --durations), started first, in this order
FIRST = ("test_reproduce", "test_docs", "test_bit_identity", "test_compiled_anfis", "test_compiled_mekf")
# modules that compile the same structures, on one worker: the docs' notebook 08 runs the reproduction that
# test_reproduce runs (other sizes, the same loops), and finds them compiled; test_hardening's stuck magnetometer
# flies the loop of test_compiled_mekf's stuck-field case
SHARED = {
    "test_reproduce": "reproduction",
    "test_docs": "reproduction",
    "test_compiled_mekf": "mekf",
    "test_hardening": "mekf",
}


def _module(item: pytest.Item) -> str:
    return item.path.stem


def _group(item: pytest.Item) -> str:
    mark = item.get_closest_marker("xdist_group")
    assert mark is not None
    return mark.args[0] if mark.args else mark.kwargs["name"]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Give every test without an ``xdist_group`` its module's (or :data:`SHARED`'s); queue :data:`FIRST` first,
    and the tests other modules put in a :data:`SHARED` group before that group's own."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(SHARED.get(_module(item), _module(item))))
    rank = {name: i for i, name in enumerate(FIRST)}

    def order(item: pytest.Item) -> int:
        guest = _group(item) in SHARED.values() and _module(item) not in SHARED
        return -1 if guest else rank.get(_module(item), len(FIRST))

    items.sort(key=order)  # stable: the order within a rank is kept
