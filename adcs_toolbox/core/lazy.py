"""A package's public names imported from their modules on first use (a module-level ``__getattr__``).

Used by the packages whose names pull in heavy libraries (:mod:`adcs_toolbox.sim`'s python-control
bridges, :mod:`adcs_toolbox.anfis` and :mod:`adcs_toolbox.experiments`, which import scikit-learn,
python-control or pandas), so that importing the package loads only what is asked for.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, namespace: dict, names: Mapping[str, str], modules: Collection[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list]]:
    """The package's ``__getattr__`` and ``__dir__`` for names imported when first asked for.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    namespace : dict
        Its ``globals()`` (a name, once imported, is kept there; ``__dir__`` lists it and ``__all__``).
    names : mapping of str to str
        Public name to the submodule (relative to ``package``) that defines it.
    modules : collection of str, optional
        Submodules returned themselves when asked for by name (e.g. deprecated aliases of moved modules).

    Returns
    -------
    tuple
        ``(__getattr__, __dir__)``, to assign at the package's top level.
    """

    def __getattr__(name: str) -> Any:
        if name in names:
            value = getattr(import_module(f"{package}.{names[name]}"), name)
            namespace[name] = value
            return value
        if name in modules:
            return import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list:
        return sorted(set(namespace) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__
