"""Source lines that copy an array element by element, for the code the engine generates.

numba lowers an array-to-array slice assignment (``y[:] = x[a:b]``) with a shape check whose formatted error
message compiles the first time in a process (about 3 s on a 2-core machine; CHANGELOG, issue 31) and costs some
90 ms for each further one; the generated loop (:mod:`adcs_toolbox.sim.codegen`) and the adapters derived from
declarations (:mod:`adcs_toolbox.sim.derive`) copy with these lines instead. The arithmetic is a copy: the same bits.
"""

from __future__ import annotations

__all__ = ["element_copy"]


def element_copy(target: str, source: str, shape: tuple, depth: int, extents: tuple | None = None) -> list:
    """Source lines, ``depth`` levels deep, that assign ``target`` of ``shape`` element by element from ``source``.

    Parameters
    ----------
    target, source : str
        The assigned element and its value, as source text; in both ``{index}`` stands for the element's index
        and ``{flat}`` for its position in C order.
    shape : tuple of int
        The target's shape; a scalar (``()``) is one element.
    depth : int
        Indentation levels of the outermost loop.
    extents : tuple of str, optional
        The loops' trip counts as source text read at run time (``"xs0.shape[0]"``), one per axis of ``shape``;
        by default the numbers of ``shape``. In the generated loop's step loop the copies run to an array's
        length: LLVM unrolls a constant trip count into stores whose addresses it hoists out of the step
        loop, and the values kept live then slowed the calls of the step loop by some 20 %
        (``benchmarks/bench_refactor.py``, the Table 2 PD loop; CHANGELOG).

    Returns
    -------
    list of str
        The lines (none when the shape holds no element).
    """
    dims = tuple(shape) or (1,)
    if not all(dims):
        return []  # nothing to copy
    names = [f"e{d}_" for d in range(len(dims))]
    counts = extents if extents is not None else dims
    lines = [f"{'    ' * (depth + d)}for {name} in range({n}):" for d, (name, n) in enumerate(zip(names, counts))]
    flat = names[0]
    for name, n in zip(names[1:], dims[1:]):
        flat = f"({flat}) * {n} + {name}"
    where = {"index": ", ".join(names), "flat": flat}
    lines.append(f"{'    ' * (depth + len(dims))}{target.format(**where)} = {source.format(**where)}")
    return lines
