"""The source of a compiled diagram's loop, generated from its blocks' compiled steps.

:func:`generate` writes one Python function, ``engine_loop``, for a diagram's structure
(see :mod:`adcs_toolbox.sim.compiled` for what it does, step by step); the kernels it
calls are bound as globals, and named with their identities in the text (so that the
text, which names the file numba caches, changes with them).
"""

from __future__ import annotations

import math

import numpy as np

from adcs_toolbox.core import cache
from adcs_toolbox.core._kernels import all_finite, kernel
from adcs_toolbox.sim.block import CompiledStep
from adcs_toolbox.sim.copy_source import element_copy
from adcs_toolbox.sim.diagram import Diagram

__all__ = ["LoopSource", "generate", "kernels_of"]


@kernel
def _fail(fail_step, fail_seq, fail_check, fail_time, b, step, seq, check, t) -> None:
    """Record run ``b``'s first non-finite value: engine step, detection order, check index, time (s)."""
    if fail_step[b] < 0:
        fail_step[b] = step
        fail_seq[b] = seq
        fail_check[b] = check
        fail_time[b] = t


def kernels_of(spec: CompiledStep) -> tuple:
    """The step's kernels in the order output, update, step, project, rate (None where absent)."""
    return (spec.output, spec.update, spec.step, spec.project, spec.rate)


class LoopSource:
    """The generated loop's source, line by line, and the names it binds."""

    def __init__(self, diagram: Diagram, specs: list) -> None:
        self.diagram, self.specs = diagram, specs
        self.lines: list[str] = []
        self.globals: dict = {"np": np, "_finite": all_finite, "_fail": _fail, "_scrub": _scrub}
        self.checks: list = []  # (block index, signal), in the loop's order
        self.args: list[str] = []
        self.logs: list = []  # (block index, port, variable)
        self.guard_at = 0
        self.identities: list[str] = []  # which kernel each global is: part of the text, so of the file's name

    def emit(self, depth: int, line: str) -> None:
        self.lines.append("    " * depth + line)

    def copy(self, depth: int, target: str, source: str, shape: tuple, array: str, axis: int = 0) -> None:
        """``target = source`` element by element (:func:`~adcs_toolbox.sim.copy_source.element_copy`), each loop
        running to the length of ``array``'s axes from ``axis`` on, read at run time."""
        extents = tuple(f"{array}.shape[{axis + d}]" for d in range(len(shape)))
        self.lines += element_copy(target, source, shape, depth, extents)

    def out_var(self, i: int, port: str) -> str:
        return f"y{i}_{port}"

    def computed(self, i: int) -> list:
        """The output ports of block ``i`` its ``output`` kernel writes (not state columns)."""
        views = {name for name, _, _ in self.specs[i].state_outputs}
        return [p for p in self.diagram.blocks[i].outputs if p.name not in views]

    def inputs(self, i: int) -> str:
        """The block's input rows, as flat call arguments (each followed by ``, ``)."""
        names = []
        for port in self.diagram.blocks[i].inputs:
            w = self.diagram.wiring[i][port.name]
            names.append(f"u{i}_{port.name}" if w.source_block is None else self.out_var(w.source_block, w.source_port))
        return "".join(n + ", " for n in names)

    def params(self, i: int) -> str:
        return "".join(f"p{i}_{j}, " for j in range(len(self.specs[i].params)))

    def draws(self, i: int, phase: str) -> str:
        """The sample's rows of the block's draws of ``phase`` (a constant row has a leading axis of 1)."""
        return "".join(f"r{i}_{j}[sm{i} if r{i}_{j}.shape[0] > 1 else 0], " for j in self.specs[i].phase_draws(phase))

    def sampled(self) -> list:
        """Blocks with a kernel at their samples (an output or an update), by index."""
        return [
            i
            for i, (b, spec) in enumerate(zip(self.diagram.blocks, self.specs))
            if spec.output is not None or (not b.continuous and b.n_states and spec.update is not None)
        ]

    def check_ports(self, depth: int, i: int, ports: list, buffer: str) -> None:
        """One finiteness check of a block's output buffer; on failure :func:`_scrub` finds the ports.

        The constants passed to :func:`_scrub` and :func:`_fail` are ``np.int64`` values and arrays, not literals:
        numba compiles a function called with literal arguments again for every distinct value (a fraction of a
        second each, for every block of every new structure)."""
        c = len(self.checks)
        bounds, start = [0], 0
        for port in ports:
            self.checks.append((i, port.name))
            start += math.prod(port.shape) if port.shape else 1
            bounds.append(start)
        self.emit(depth, f"if not _finite({buffer}):")
        self.emit(
            depth + 1,
            f"if _scrub({buffer}, np.array({tuple(bounds)}, dtype=np.int64), np.int64({c}), np.int64(NCHECK), "
            "fail_step, fail_seq, fail_check, fail_time, b, k, t, raise_now):",
        )
        self.emit(depth + 2, "break")

    def check(self, depth: int, i: int, signal: str, var: str, step: str, t: str) -> None:
        """A finiteness check of ``var``; on failure record it, stop the run (raise) or zero it (mark)."""
        c = len(self.checks)
        self.checks.append((i, signal))
        self.emit(depth, f"if not _finite({var}):")
        self.emit(
            depth + 1,
            f"_fail(fail_step, fail_seq, fail_check, fail_time, b, {step}, k * NCHECK + {c}, np.int64({c}), {t})",
        )
        self.emit(depth + 1, "if raise_now:")
        self.emit(depth + 2, "break")
        self.emit(depth + 1, f"{var}[:] = 0.0")


@kernel
def _scrub(buf, bounds, c0, ncheck, fail_step, fail_seq, fail_check, fail_time, b, k, t, raise_now) -> bool:
    """The ports ``bounds[j]:bounds[j + 1]`` of a block's output buffer, in order: a non-finite one is
    recorded (check ``c0 + j`` of step ``k``, run ``b``'s first failure only) and zeroed; True when the run
    stops there (``raise_now``)."""
    for j in range(len(bounds) - 1):
        ok = True
        for m in range(bounds[j], bounds[j + 1]):
            if not math.isfinite(buf[m]):
                ok = False
                break
        if not ok:
            _fail(fail_step, fail_seq, fail_check, fail_time, b, k, k * ncheck + c0 + j, c0 + j, t)
            if raise_now:
                return True
            for m in range(bounds[j], bounds[j + 1]):
                buf[m] = 0.0
    return False


def _bind(src: LoopSource) -> None:
    """Arguments and kernels of the loop."""
    d = src.diagram
    for i, (block, spec) in enumerate(zip(d.blocks, src.specs)):
        src.args.append(f"X{i}")
        src.args += [f"P{i}_{j}" for j in range(len(spec.params))]
        for name, kern in zip(("output", "update", "step", "project", "rate"), kernels_of(spec)):
            if kern is not None:
                src.globals[f"K{i}_{name}"] = kern
                src.identities.append(f"# K{i}_{name} = {cache.identity(kern)}")
        for port in block.inputs:
            if d.wiring[i][port.name].source_block is None:
                src.args.append(f"d{i}_{port.name}")
        src.args += [f"D{i}_{j}" for j in range(len(spec.draws))]
        for port in block.outputs:  # every port has a log buffer: which are written is an argument, not structure
            var = f"L{i}_{port.name}"
            src.args.append(var)
            src.logs.append((i, port, var))
    src.args += ["fail_step", "fail_seq", "fail_check", "fail_time", "guard_k", "guard_rate"]


def _in_place(src: LoopSource) -> set:
    """Continuous blocks that step their state in place: the only continuous block, reading no column of it."""
    d = src.diagram
    cont = [i for i, b in enumerate(d.blocks) if b.continuous]
    if len(cont) != 1:
        return set()
    i = cont[0]
    views = {name for name, _, _ in src.specs[i].state_outputs}
    reads_itself = any(
        w.source_block == i and w.source_port in views for w in (d.wiring[i][p.name] for p in d.blocks[i].inputs)
    )
    return set() if reads_itself else {i}


def _buffers(src: LoopSource, depth: int) -> None:
    """Work buffers and output rows, allocated once per call (outputs of a block: slices of one row)."""
    d = src.diagram
    in_place = _in_place(src)
    for i, (block, spec) in enumerate(zip(d.blocks, src.specs)):
        n = block.n_states
        src.emit(depth, f"xs{i} = np.zeros({n})")
        if not block.continuous and spec.update is not None:
            src.emit(depth, f"xn{i} = np.zeros({n})")
        if block.continuous:
            src.emit(depth, f"wk{i} = np.zeros({tuple(spec.work_shape)})")
            src.emit(depth, f"xw{i} = xs{i}" if i in in_place else f"xw{i} = np.zeros({n})")
        views = {name: (a, z) for name, a, z in spec.state_outputs}
        for port in block.outputs:
            if port.name in views:
                a, z = views[port.name]
                src.emit(depth, f"{src.out_var(i, port.name)} = xs{i}[{a}:{z}]")
        sizes = [_size(p) for p in src.computed(i)]
        if sizes:
            src.emit(depth, f"yb{i} = np.zeros({sum(sizes)})")
        start = 0
        for port, size in zip(src.computed(i), sizes):
            row = f"yb{i}[{start}:{start + size}]"
            if len(port.shape) > 1:
                row += f".reshape({tuple(port.shape)})"
            src.emit(depth, f"{src.out_var(i, port.name)} = {row}")
            start += size
        for port in block.inputs:
            if d.wiring[i][port.name].source_block is None:
                src.emit(depth, f"u{i}_{port.name} = d{i}_{port.name}[0]")


def _size(port) -> int:
    return int(np.prod(port.shape, dtype=np.int64)) if port.shape else 1


def _per_run_start(src: LoopSource, depth: int) -> None:
    for i, spec in enumerate(src.specs):
        src.copy(depth, f"xs{i}[{{index}}]", f"X{i}[b, {{index}}]", (src.diagram.blocks[i].n_states,), f"xs{i}")
        for j, batched in enumerate(spec.batched):
            cut = f"P{i}_{j}[b if P{i}_{j}.shape[0] > 1 else 0]" if batched else f"P{i}_{j}"
            src.emit(depth, f"p{i}_{j} = {cut}")
        for j in range(len(spec.draws)):
            src.emit(depth, f"r{i}_{j} = D{i}_{j}[:, b - d0 if D{i}_{j}.shape[1] > 1 else 0]")


def _outputs(src: LoopSource, depth: int) -> None:
    """Sampled outputs, one finiteness check per block (the ports are checked one by one only on failure)."""
    d = src.diagram
    for i in d.order:
        spec = src.specs[i]
        if spec.output is None:
            continue
        computed = src.computed(i)
        ys = ", ".join(src.out_var(i, p.name) for p in computed)
        u = src.inputs(i)  # every input; a block without feed-through must not read them in output()
        src.emit(depth, f"if k == nx{i}:")
        src.emit(depth + 1, f"K{i}_output(t, xs{i}, {u}{src.params(i)}{src.draws(i, 'output')}{ys})")
        if not computed:
            continue
        src.check_ports(depth + 1, i, computed, f"yb{i}")


def _updates(src: LoopSource, depth: int) -> None:
    d = src.diagram
    for i, (block, spec) in enumerate(zip(d.blocks, src.specs)):
        if block.continuous or not block.n_states or spec.update is None:
            continue
        src.emit(depth, f"if k == nx{i}:")
        rows = src.draws(i, "update")
        src.emit(depth + 1, f"K{i}_update(t, xs{i}, {src.inputs(i)}{src.params(i)}{rows}ticks[{i}] * dt, xn{i})")
        src.check(depth + 1, i, "<state>", f"xn{i}", "k", "t")
        src.copy(depth + 1, f"xs{i}[{{index}}]", f"xn{i}[{{index}}]", (block.n_states,), f"xs{i}")


def _integrate(src: LoopSource, depth: int) -> None:
    d = src.diagram
    cont = [i for i, b in enumerate(d.blocks) if b.continuous]
    in_place = _in_place(src)
    src.guard_at = len(src.checks)
    guarded = [(c, i) for c, i in enumerate(cont) if src.specs[i].rate is not None]
    if guarded:
        src.emit(depth, "if k == ng:")
        src.emit(depth + 1, "ng += guard_every")
        for c, i in guarded:
            src.emit(depth + 1, f"rate = K{i}_rate(xs{i})")
            src.emit(depth + 1, f"if rate * h > limit and guard_k[b, {c}] < 0:")
            src.emit(depth + 2, f"guard_k[b, {c}] = k")
            src.emit(depth + 2, f"guard_rate[b, {c}] = rate")
    for i in cont:  # every block steps from the states of t_k (the outputs it reads stay those of t_k)
        if i not in in_place:
            src.copy(depth, f"xw{i}[{{index}}]", f"xs{i}[{{index}}]", (d.blocks[i].n_states,), f"xs{i}")
        src.emit(depth, "for sub in range(substeps):")
        src.emit(depth + 1, f"K{i}_step(t + sub * h, xw{i}, {src.inputs(i)}{src.params(i)}h, wk{i}, xw{i})")
        if src.specs[i].project is not None:
            src.emit(depth, f"K{i}_project(xw{i})")
        src.check(depth, i, "<state>", f"xw{i}", "k + 1", "t + dt")
    for i in cont:
        if i not in in_place:
            src.copy(depth, f"xs{i}[{{index}}]", f"xw{i}[{{index}}]", (d.blocks[i].n_states,), f"xs{i}")


def generate(diagram: Diagram, specs: list) -> LoopSource:
    """The loop's source for a diagram whose blocks all compile (see the module docs).

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    specs : list of CompiledStep
        Their compiled steps.

    Returns
    -------
    LoopSource
        The source (``.lines``), the globals it needs and its finiteness checks.
    """
    src = LoopSource(diagram, specs)
    _bind(src)
    src.emit(
        0,
        "def engine_loop(b0, b1, d0, n_steps, dt, substeps, log_every, raise_now, ticks, limit, guard_every, logged, ",
    )
    src.emit(1, ", ".join(src.args) + "):")
    src.emit(1, "h = dt / substeps")
    _buffers(src, 1)
    src.emit(1, "for b in range(b0, b1):")
    _per_run_start(src, 2)
    src.emit(2, "nlog = 0")
    src.emit(2, "row = 0")
    src.emit(2, "ng = 0")
    for i in src.sampled():
        src.emit(2, f"nx{i} = 0")
        src.emit(2, f"sm{i} = 0")
    src.emit(2, "for k in range(n_steps + 1):")
    src.emit(3, "t = k * dt")
    _outputs(src, 3)
    src.emit(3, "if k == nlog:")  # counters, not modulos: one comparison per block and step
    for j, (i, port, var) in enumerate(src.logs):
        src.emit(4, f"if logged[{j}]:")
        if port.shape:
            src.copy(5, f"{var}[b, row, {{index}}]", f"{src.out_var(i, port.name)}[{{index}}]", port.shape, var, 2)
        else:
            src.emit(5, f"{var}[b, row] = {src.out_var(i, port.name)}[0]")
    src.emit(4, "nlog += log_every")
    src.emit(4, "row += 1")
    src.emit(3, "if k == n_steps:")
    src.emit(4, "break")
    _updates(src, 3)
    _integrate(src, 3)
    for i in src.sampled():
        src.emit(3, f"if k == nx{i}:")
        src.emit(4, f"nx{i} += ticks[{i}]")
        src.emit(4, f"sm{i} += 1")
    for i in range(len(diagram.blocks)):
        src.copy(2, f"X{i}[b, {{index}}]", f"xs{i}[{{index}}]", (diagram.blocks[i].n_states,), f"xs{i}")
    src.lines.insert(0, f"NCHECK = {max(1, len(src.checks))}\n")
    src.lines[:0] = [*src.identities, ""]
    return src
