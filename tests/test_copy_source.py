"""The element-by-element copy lines of the generated code: they copy what numpy's assignment copies."""

import numpy as np
import pytest

from adcs_toolbox.sim.copy_source import element_copy


def _run(lines: list, names: dict) -> None:
    exec("\n".join(["def f():", *lines, "    return"]), names)  # noqa: S102 - the tested source
    names["f"]()


@pytest.mark.parametrize("shape", [(3,), (2, 3), (2, 1, 4), ()])
def test_the_lines_copy_every_element_in_place(shape):
    source = np.arange(1.0, 1.0 + np.prod(shape, dtype=int)).reshape(shape or (1,))
    target = np.zeros((2, *(shape or (1,))))
    _run(element_copy("target[1, {index}]", "source[{index}]", shape, 1), {"target": target, "source": source})
    np.testing.assert_array_equal(target[1], source)
    np.testing.assert_array_equal(target[0], 0.0)


def test_flat_positions_read_a_flat_source_in_c_order():
    flat = np.arange(6.0)
    target = np.zeros((2, 3))
    _run(element_copy("target[{index}]", "flat[10 - 10 + {flat}]", (2, 3), 1), {"target": target, "flat": flat})
    np.testing.assert_array_equal(target, flat.reshape(2, 3))


def test_extents_are_read_at_run_time():
    source, target = np.arange(4.0), np.zeros(4)
    lines = element_copy("target[{index}]", "source[{index}]", (4,), 1, ("target.shape[0]",))
    assert "range(target.shape[0])" in lines[0]
    _run(lines, {"target": target, "source": source})
    np.testing.assert_array_equal(target, source)


def test_an_empty_shape_copies_nothing():
    assert element_copy("t[{index}]", "s[{index}]", (0, 3), 1) == []
