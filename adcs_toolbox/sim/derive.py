"""Both engines' code of a declared block, derived from its :class:`~adcs_toolbox.sim.declaration.Declaration`.

From a block's ports, state layout and declaration this module writes, once per *structure*
(the kernels, how their arguments bind, the shapes; not the parameter values):

* one numba module (source text in the checked cache of :mod:`adcs_toolbox.core.cache`, as
  the compiled loops are) holding, per kernel, a batched loop over the runs (``R_<role>``,
  what the Python loop calls) and an adapter in the compiled engine's convention
  (``A_<role>``, see :class:`~adcs_toolbox.sim.compiled_step.CompiledStep`);
* the Python methods (``output``, ``update``, ``held_step``, ``project``, ``rotation_rate``)
  that draw the declared draws from ``ctx.rng`` in their declared order and call those loops.

Both call the block's own per-run kernels, so the engines give the same bits. A kernel's
arguments are bound by name (:class:`~adcs_toolbox.sim.declaration.Declaration` lists the
names); an unknown or ambiguous name is refused, naming the block, the kernel and the name.
"""

from __future__ import annotations

import hashlib
import inspect
import linecache
import math
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np

from adcs_toolbox.core import cache
from adcs_toolbox.core._tiered import proven, tiered
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim.compiled_step import CompiledStep
from adcs_toolbox.sim.copy_source import element_copy
from adcs_toolbox.sim.declaration import ROLES, Declaration

__all__ = ["PythonMethods", "batched_kernels", "compiled_step", "python_methods"]

_SPECIAL = {  # names a role's kernel may take besides fields, ports, parameters and draws
    "output": ("t", "x"),
    "update": ("t", "dt", "x", "x_next"),
    "step": ("t", "h", "x", "x_next", "work"),
    "project": ("x",),
    "rate": ("x",),
}
_MODULES: dict = {}  # (numba module text, cache folder) -> its dispatchers by name
# from about this many runs on, a state output's copy as row items beats numpy's 2-D copy (_state_columns)
_STATE_COPY_ROWS = 1000
_STEP_FIELDS: dict = {}  # (plan, dispatchers) -> the CompiledStep fields of that structure
_DERIVED: dict = {}  # structure key -> (plan, numba module text, code object of the Python methods)


class PythonMethods(NamedTuple):
    """The Python loop's methods of a declared block (signatures as the :class:`~adcs_toolbox.sim.Block` methods)."""

    output: Callable
    update: Callable
    held_step: Callable
    project: Callable
    rotation_rate: Callable


class _Plan:
    """How each kernel's arguments bind for one block: per role, ``(name, kind, what)`` triples."""

    def __init__(self, block, decl: Declaration) -> None:
        self.block, self.decl = block, decl  # the block only while binding (the plan is kept by structure)
        self.state, self.input_ports = block.state, block.inputs
        self.inputs = {p.name: p for p in block.inputs}
        self.outputs = {p.name: p for p in block.outputs}
        self.fields = block.state.fields
        for port, name in decl.state_outputs.items():
            if port not in self.outputs or name not in self.fields:
                raise ValidationError(
                    f"Block {block.name!r}: `state_outputs` maps {port!r} to {name!r}; expected an output port "
                    f"({', '.join(self.outputs)}) and a state field ({', '.join(self.fields) or 'none'})."
                )
        self.args = {role: self._bind(role, kern) for role, kern in zip(ROLES, decl.kernels()) if kern is not None}
        shown = {**decl.state_outputs, **decl.param_outputs}
        self.computed = [p for p in block.outputs if p.name not in shown]
        # the output buffers the compiled engine passes: a discrete block copies its state outputs into its own
        self.ys = [p for p in block.outputs if not (block.continuous and p.name in decl.state_outputs)]
        written = {what for _, kind, what in self.args.get("output", ()) if kind == "output"}
        missing = [p.name for p in self.computed if p.name not in written]
        if missing:
            raise ValidationError(
                f"Block {block.name!r}: output port(s) {missing} are neither `state_outputs` nor arguments of the "
                "declared `output` kernel."
            )
        if block.continuous and decl.step is None:
            raise ValidationError(f"Block {block.name!r} is continuous: its declaration needs a `step` kernel.")
        # outputs the update reads: the compiled engine keeps this sample's value in a parameter buffer
        self.read = [what for _, kind, what in self.args.get("update", ()) if kind == "read"]
        del self.block

    def _bind(self, role: str, kern) -> list:
        decl, block = self.decl, self.block
        try:
            names = list(inspect.signature(getattr(kern, "py_func", kern)).parameters)
        except (TypeError, ValueError):
            raise ValidationError(
                f"Block {block.name!r}: its {role} kernel {kern!r} has no Python signature."
            ) from None
        bound = []
        for name in names:
            found = [("special", name)] if name in _SPECIAL[role] else []
            if name in self.fields:
                found.append(("field", name))
            base = name[: -len("_next")]
            if role in ("update", "step") and name.endswith("_next") and base in self.fields:
                found.append(("field_next", base))
            if role not in ("project", "rate"):
                if name in self.inputs and not (role == "output" and block.continuous):
                    found.append(("input", name))
                shown = name in decl.state_outputs or name in decl.param_outputs
                if name in self.outputs and role in ("output", "update") and not shown:
                    found.append(("output" if role == "output" else "read", name))
                if name in decl.params:
                    found.append(("param", name))
                if name in decl.draws and decl.draws[name].phase == role:
                    found.append(("draw", name))
            if len(found) != 1:
                why = "names nothing it may take" if not found else f"is ambiguous ({[k for k, _ in found]})"
                raise ValidationError(
                    f"Block {block.name!r}: argument {name!r} of its {role} kernel "
                    f"{getattr(kern, '__name__', kern)} {why}; a {role} kernel takes {', '.join(_SPECIAL[role])}, "
                    "state fields, input and output ports, parameters and its phase's draws, by name."
                )
            bound.append((name, *found[0]))
        return bound

    def columns(self, name: str) -> tuple:
        """``(start, stop, shape)`` of a state field."""
        cut = self.state.slice(name)
        return cut.start, cut.stop, self.fields[name]


def _row(var: str, scalar: bool = False) -> str:
    """The run's row of a batched operand of leading axis 1 or B."""
    r = f"(b if {var}.shape[0] > 1 else 0)"
    return f"{var}[{r}:{r} + 1]" if scalar else f"{var}[{r}]"


def _field(var: str, lead: str, cols: tuple) -> str:
    start, stop, shape = cols
    text = f"{var}[{lead}{start}:{stop}]"
    return text + f".reshape({tuple(shape)})" if len(shape) > 1 else text


def _source(kind: str, what: str) -> str:
    """The batched loop's parameter an argument comes from."""
    return {
        "special": what,
        "field": "x",
        "field_next": "x_next",
        "input": f"u_{what}",
        "read": f"o_{what}",
        "output": f"y_{what}",
        "param": f"p_{what}",
        "draw": f"d_{what}",
    }[kind]


def _batched_arg(plan: _Plan, kind: str, what: str) -> str:
    """The argument of a run ``b`` in the batched loop."""
    if kind == "special":
        return {"x": "x[b]", "x_next": "x_next[b]"}.get(what, what)
    if kind in ("field", "field_next"):
        return _field("x" if kind == "field" else "x_next", "b, ", plan.columns(what))
    if kind in ("input", "read"):
        port = plan.inputs[what] if kind == "input" else plan.outputs[what]
        return _row(_source(kind, what), not port.shape)
    if kind == "output":
        return f"y_{what}[b:b + 1]" if not plan.outputs[what].shape else f"y_{what}[b]"
    if kind == "param":
        return _row(f"p_{what}") if what in plan.decl.tables else f"p_{what}"
    return _row(f"d_{what}")


def _sources(plan: _Plan, role: str) -> list:
    """The batched loop's parameters after ``B``, in the order the kernel first uses them."""
    found: list = []
    for _, kind, what in plan.args[role]:
        source = _source(kind, what)
        if source != "work" and source not in found:
            found.append(source)
    return found


def _batched(plan: _Plan, role: str) -> list:
    """``R_<role>``: the kernel over the runs of batched operands."""
    lines = [f"def R_{role}(B, {', '.join(_sources(plan, role))}):"]
    if any(what == "work" for _, kind, what in plan.args[role] if kind == "special"):
        lines.append(f"    work = np.empty({tuple(plan.decl.work_shape)})")
    call = f"K_{role}({', '.join(_batched_arg(plan, kind, what) for _, kind, what in plan.args[role])})"
    if role == "rate":
        lines += ["    best = 0.0", "    for b in range(B):", f"        rate = {call}", "        if rate > best:"]
        lines += ["            best = rate", "    return best"]
    else:
        lines += ["    for b in range(B):", f"        {call}"]
    return lines


def _convention(plan: _Plan, role: str) -> list:
    """The compiled engine's arguments of ``role`` (:class:`CompiledStep`), as adapter parameter names."""
    if role in ("project", "rate"):
        return ["x"]
    names = ["t", "x", *(f"u_{p.name}" for p in plan.input_ports), *(f"p_{n}" for n in plan.decl.params)]
    names += [f"q_{n}" for n in plan.read]
    if role != "step":
        names += [f"d_{n}" for n, d in plan.decl.draws.items() if d.phase == role]
    tail = {"output": [f"y_{p.name}" for p in plan.ys], "update": ["dt", "x_next"], "step": ["h", "work", "x_next"]}
    return names + tail[role]


def _run_arg(plan: _Plan, kind: str, what: str) -> str:
    """The argument of the adapter's run (one run's rows)."""
    if kind in ("field", "field_next"):
        return _field("x" if kind == "field" else "x_next", "", plan.columns(what))
    return {"special": what, "read": f"q_{what}"}.get(kind, _source(kind, what))


def _adapter(plan: _Plan, role: str) -> list:
    """``A_<role>``: the kernel in the compiled engine's convention, with the state outputs' copies."""
    lines = [f"def A_{role}({', '.join(_convention(plan, role))}):"]
    names = {what for _, kind, what in plan.args.get(role, ()) if kind == "field_next"}
    if role == "update" and not any(what == "x_next" for _, kind, what in plan.args[role] if kind == "special"):
        for name in plan.fields:  # the fields the kernel does not write keep their value
            if name not in names:
                start, stop, _ = plan.columns(name)
                lines += element_copy("x_next[{index}]", f"x[{start} + {{flat}}]", (stop - start,), 1)
    if role in plan.args:
        call = f"K_{role}({', '.join(_run_arg(plan, kind, what) for _, kind, what in plan.args[role])})"
        lines.append(f"    return {call}" if role == "rate" else f"    {call}")
    if role == "output":
        copied = {p.name for p in plan.ys}  # a discrete block's state outputs (a continuous one's are views)
        for port, name in plan.decl.state_outputs.items():
            if port not in copied:
                continue
            start = plan.columns(name)[0]
            lines += element_copy(f"y_{port}[{{index}}]", f"x[{start} + {{flat}}]", plan.outputs[port].shape, 1)
        for port, name in plan.decl.param_outputs.items():
            lines += element_copy(f"y_{port}[{{index}}]", f"p_{name}[{{flat}}]", plan.outputs[port].shape, 1)
        for n in plan.read:
            lines += element_copy(f"q_{n}[{{index}}]", f"y_{n}[{{index}}]", plan.outputs[n].shape, 1)
    if len(lines) == 1:
        lines.append("    return")
    return lines


def _roles(plan: _Plan) -> tuple:
    """``(batched, adapted)``: the roles with a batched loop and those with an adapter."""
    batched = tuple(plan.args)
    adapted: list[str] = [r for r in ("update", "step") if r in plan.args]
    if plan.ys:
        adapted.insert(0, "output")
    adapted += [r for r in ("project", "rate") if r in plan.args and [a[0] for a in plan.args[r]] != ["x"]]
    return batched, tuple(adapted)


def _module_text(plan: _Plan) -> str:
    """The source of the block structure's ``R_*`` and ``A_*`` functions (its kernels named with their identities)."""
    batched, adapted = _roles(plan)
    kernels = dict(zip(ROLES, plan.decl.kernels()))
    lines = [f"# K_{role} = {cache.identity(kernels[role])}" for role in plan.args]
    lines += ["import numpy as np", ""]
    for role in batched:
        lines += ["", *_batched(plan, role), ""]
    for role in adapted:
        lines += ["", *_adapter(plan, role), ""]
    return "\n".join(lines) + "\n"


def _module(plan: _Plan, text: str) -> dict:
    """The dispatchers of ``text``, loaded once per process and cache folder (their machine code is saved there)."""
    key = (text, str(cache.cache_root()))
    found = _MODULES.get(key)
    if found is None:
        kernels = dict(zip(ROLES, plan.decl.kernels()))
        found = _MODULES[key] = _load(text, {f"K_{r}": kernels[r] for r in plan.args}, *_roles(plan))
    return found


def _load(text: str, kernels: dict, batched: tuple, adapted: tuple) -> dict:
    """Compile the module's functions with numba, cached beside its source in the checked cache."""
    digest = hashlib.sha256(text.encode())
    digest.update(cache.package_digest())
    for kern in kernels.values():  # a user's kernel: the functions it calls in its own file
        source = inspect.getsourcefile(getattr(kern, "py_func", kern)) or ""
        if Path(source).is_file():
            digest.update(Path(source).read_bytes())
    digest.update(numba.__version__.encode())
    name = f"adcs_block_{digest.hexdigest()[:20]}"
    root = cache.cache_root()
    path = root / "blocks" / f"{name}.py"
    on_disk = cache.write_source(path, text, root)
    filename = str(path) if on_disk else f"<{name}, compiled in memory>"
    if not on_disk:
        linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)
    module = types.ModuleType(name)
    module.__file__ = filename
    module.__dict__.update(kernels, np=np)
    exec(compile(text, filename, "exec"), module.__dict__)  # the checked text, never a .pyc
    sys.modules[name] = module
    found = {}
    interpret = all(map(proven, kernels.values()))  # the package's kernels: interpreted until compiling pays
    for fn in [f"R_{r}" for r in batched] + [f"A_{r}" for r in adapted]:
        dispatcher = numba.njit(nogil=True)(getattr(module, fn))
        found[fn] = tiered(cache.enable(dispatcher) if on_disk else dispatcher, interpret)  # until compiling pays
        setattr(module, fn, found[fn])
    return found


def _check_param_outputs(block, decl: Declaration) -> None:
    """Refuse a ``param_outputs`` entry that is no output port (nor state output) shown by a table of its size."""
    if not decl.param_outputs:
        return
    outputs = {p.name: p for p in block.outputs}
    for port, name in decl.param_outputs.items():
        shape = decl.params[name].shape
        if port not in outputs or port in decl.state_outputs or shape[1:] != (outputs[port].size,):
            raise ValidationError(
                f"Block {block.name!r}: `param_outputs` maps {port!r} to the table {name!r} of shape {shape}; "
                "expected an output port that is no state output and a table (1 or B, port size)."
            )


def _derived(block, decl: Declaration) -> tuple:
    """``(plan, dispatchers, code of the Python methods)`` of the block's structure, derived once per process."""
    _check_param_outputs(block, decl)  # the tables' shapes are not structure: checked at every derivation
    draws = tuple((n, d.phase, d.kind, d.sqrt_dt, tuple(d.tail)) for n, d in decl.draws.items())
    key: tuple = (block.inputs, block.outputs, tuple(block.state.fields.items()), block.continuous, decl.kernels())
    key += (tuple(decl.params), decl.tables, draws, tuple(decl.state_outputs.items()), decl.work_shape)
    key += (tuple(decl.param_outputs.items()),)
    found = _DERIVED.get(key)
    if found is None:
        plan = _Plan(block, decl)
        code = compile(_python_source(plan), f"<{type(block).__name__}'s derived methods>", "exec")
        found = _DERIVED[key] = (plan, _module_text(plan), code)
    plan, text, code = found
    return plan, _module(plan, text), code


def compiled_step(block, decl: Declaration) -> CompiledStep:
    """The block's :class:`CompiledStep`, derived from its declaration.

    Parameters
    ----------
    block : Block
        The block (its ports, state layout and whether it is continuous).
    decl : Declaration
        What :meth:`~adcs_toolbox.sim.Block.declaration` returned.

    Returns
    -------
    CompiledStep
    """
    plan, found, _ = _derived(block, decl)
    fixed = _STEP_FIELDS.get((id(plan), id(found)))
    if fixed is None:  # what the structure fixes, once (both objects are kept for the process: ids stay theirs)
        fixed = _STEP_FIELDS[(id(plan), id(found))] = _step_fields(block, decl, plan, found)
    shapes, fields = fixed
    hidden = tuple(np.zeros(shape) for shape in shapes)  # this sample's outputs, for update
    params = tuple(decl.params.values()) + hidden
    return CompiledStep._derived(params=params, draws=tuple(decl.draws.values()), **fields)


def _step_fields(block, decl: Declaration, plan: _Plan, found: dict) -> tuple:
    """``(shapes of the hidden outputs, the fields of the block's CompiledStep that its structure fixes)``."""
    kernels = dict(zip(ROLES, decl.kernels()))

    def pick(role):
        return found.get(f"A_{role}", kernels[role])

    hidden = tuple(plan.outputs[n].shape or (1,) for n in plan.read)
    views: tuple = ()
    if block.continuous:
        views = tuple((port, *plan.columns(name)[:2]) for port, name in decl.state_outputs.items())
    return hidden, dict(
        batched=tuple(n in decl.tables for n in decl.params) + (False,) * len(hidden),
        output=found.get("A_output"),
        update=pick("update"),
        step=pick("step"),
        project=pick("project"),
        rate=pick("rate"),
        state_outputs=views,
        work_shape=decl.work_shape,
    )


def _state_columns(x: np.ndarray, start: int, width: int) -> np.ndarray:
    """A C-contiguous copy of the columns ``start : start + width`` of the ``(B, n)`` states ``x``.

    The Python loop's state outputs of a continuous block are C arrays (the kernels downstream
    see one array layout). numpy copies a ``(B, 4)`` column block of a ``(B, 7)`` array row by row
    (about 7.7 ns a row); read as ``B`` items of ``width`` floats each (a void dtype over the rows)
    it copies them in one strided pass of whole items, about 2x faster from B = 10 000 on (the same
    bytes); below about 1 000 runs its fixed cost (a few µs) makes it slower than numpy's copy.
    """
    if not x.flags.c_contiguous:  # no buffer to read items from: numpy's copy
        return np.ascontiguousarray(x[:, start : start + width])
    items = np.ndarray(
        shape=(x.shape[0],), dtype=f"V{width * x.itemsize}", buffer=x, offset=start * x.itemsize, strides=x.strides[:1]
    )
    return items.copy().view(x.dtype).reshape(x.shape[0], width)


def _draw_line(name: str, draw) -> str:
    if draw.kind == "constant":
        return f"    d_{name} = C_{name}"
    if draw.kind == "uniform":
        return f"    d_{name} = ctx.rng.uniform(T_{name})"
    scale = f"S_{name} * math.sqrt(dt)" if draw.sqrt_dt else f"S_{name}"
    return f"    d_{name} = ctx.rng.normal(T_{name}, {scale})"


_PY_SOURCES = {"u_": 'u["{}"]', "o_": 'ctx.outputs["{}"]'}  # the other sources are locals or globals of that name


def _python_source(plan: _Plan) -> str:
    """The Python methods' text (parameters, draw scales and constants are globals of each block's namespace)."""
    decl = plan.decl
    views = []
    for port, name in decl.state_outputs.items():
        start, stop, _ = plan.columns(name)
        shape = plan.outputs[port].shape
        # C-contiguous (a copy when the columns are not, B > 1): the kernels downstream see one array layout
        copy = f"state_columns(x, {start}, {stop - start})"
        column = f"({copy} if B >= STATE_COPY_ROWS else np.ascontiguousarray(x[:, {start}:{stop}]))"
        views.append(f'"{port}": {column}' + (f".reshape(B, *{tuple(shape)})" if len(shape) > 1 else ""))
    for port, name in decl.param_outputs.items():
        shape = tuple(plan.outputs[port].shape)
        views.append(f'"{port}": np.array(np.broadcast_to(p_{name}.reshape(-1, *{shape}), (B, *{shape})), order="C")')

    def call(role: str) -> str:
        args = [_PY_SOURCES.get(s[:2], "{}").format(s[2:] if s[:2] in _PY_SOURCES else s) for s in _sources(plan, role)]
        return f"R_{role}(x.shape[0], {', '.join(args)})"

    lines = ["def output(t, x, u, ctx):", "    B = x.shape[0]", *_fit(plan, "B", "    ")]
    lines += [_draw_line(n, d) for n, d in decl.draws.items() if d.phase == "output"]
    if "output" in plan.args:
        lines += [f"    y_{p.name} = np.empty((B, *{tuple(p.shape)}))" for p in plan.computed]
        lines.append(f"    {call('output')}")
    ys = [f'"{p.name}": y_{p.name}' for p in plan.computed]
    lines += [f"    return {{{', '.join(ys + views)}}}", ""]
    lines.append("def update(t, x, u, dt, ctx):")
    if "update" in plan.args:
        lines += [_draw_line(n, d) for n, d in decl.draws.items() if d.phase == "update"]
        lines += [*_fit(plan, "x.shape[0]", "    "), f"    x_next = {_next_state(plan, 'update')}"]
        lines += [f"    {call('update')}", "    return x_next"]
    else:
        lines.append("    return x")
    lines += ["", "def held_step(u):"]
    if "step" in plan.args:
        lines += [f'    u_{p.name} = u["{p.name}"]' for p in plan.input_ports]
        lines += [
            "    def step(t, x, h):",
            *_fit(plan, "x.shape[0]", "        "),
            f"        x_next = {_next_state(plan, 'step')}",
        ]
        lines += [
            f"        R_step(x.shape[0], {', '.join(_sources(plan, 'step'))})",
            "        return x_next",
            "    return step",
        ]
    else:
        lines.append("    return None")
    lines += ["", "def project(x):"]
    lines += [f"    {call('project')}", "    return x"] if "project" in plan.args else ["    return x"]
    lines += ["", "def rotation_rate(x):"]
    lines.append(f"    return float({call('rate')})" if "rate" in plan.args else "    return None")
    return "\n".join(lines) + "\n"


def _fit(plan: _Plan, batch: str, indent: str) -> list:
    """The tables' row check, run once per batch size (``FITTED`` holds the sizes checked); none without tables."""
    return [f"{indent}if {batch} not in FITTED:", f"{indent}    fit_tables({batch})"] if plan.decl.tables else []


def _next_state(plan: _Plan, role: str) -> str:
    """A new state for the kernel to write: empty when it writes every field, else a copy of ``x``."""
    names = {what for _, kind, what in plan.args[role] if kind == "field_next"}
    whole = any(what == "x_next" for _, kind, what in plan.args[role] if kind == "special")
    return "np.empty_like(x)" if whole or names == set(plan.fields) else "x.copy()"


def _table_check(block, decl: Declaration) -> tuple[Callable[[int], None], set]:
    """``(fit_tables, fitted)``: the check of the declaration's per-run tables and the batch sizes it passed.

    Every table must have 1 or ``B`` rows (the kernels index them unchecked); the tables are the
    block's own, fixed, so the generated methods check each batch size once.
    """
    tables = [(n, decl.params[n]) for n in decl.tables]
    fitted: set = set()

    def fit_tables(batch: int) -> None:
        for name, table in tables:
            if table.shape[0] not in (1, batch):
                raise ValidationError(
                    f"Block {block.name!r} ({type(block).__name__}): its table `{name}` has {table.shape[0]} rows, "
                    f"expected 1 or one per run ({batch})."
                )
        fitted.add(batch)

    return fit_tables, fitted


_METHOD_ROLES = {
    "output": "output",
    "update": "update",
    "held_step": "step",
    "project": "project",
    "rotation_rate": "rate",
}


def batched_kernels(block, decl: Declaration, methods: list) -> tuple:
    """The ``R_<role>`` dispatchers that the derived Python methods ``methods`` call.

    Parameters
    ----------
    block : Block
        The block.
    decl : Declaration
        Its declaration.
    methods : list of str
        Names of the derived methods the engine uses (``output``, ``update``, ``held_step``,
        ``project``, ``rotation_rate``).

    Returns
    -------
    tuple of ``(role, dispatcher)``
    """
    found = _derived(block, decl)[1]
    roles = [_METHOD_ROLES[name] for name in methods]
    return tuple((role, found[f"R_{role}"]) for role in roles if f"R_{role}" in found)


def python_methods(block, decl: Declaration) -> PythonMethods:
    """The Python loop's methods of a declared block, derived from its declaration.

    Parameters
    ----------
    block : Block
        The block.
    decl : Declaration
        What :meth:`~adcs_toolbox.sim.Block.declaration` returned.

    Returns
    -------
    PythonMethods
        ``output(t, x, u, ctx)``, ``update(t, x, u, dt, ctx)``, ``held_step(u)`` (None for a
        discrete block), ``project(x)`` and ``rotation_rate(x)``, as the Block methods.
    """
    plan, found, code = _derived(block, decl)
    fit_tables, fitted = _table_check(block, decl)
    namespace = {"np": np, "math": math, "fit_tables": fit_tables, "FITTED": fitted, **found}
    namespace.update(state_columns=_state_columns, STATE_COPY_ROWS=_STATE_COPY_ROWS)
    namespace.update({f"p_{n}": v for n, v in decl.params.items()})
    for n, d in decl.draws.items():
        namespace.update({f"T_{n}": tuple(d.tail), f"S_{n}": d.scale, f"C_{n}": np.full((1, *d.tail), float(d.value))})
    exec(code, namespace)
    # its state outputs are copies of state columns (C arrays), checked when the state was: not again (engine)
    namespace["output"].state_ports = frozenset(decl.state_outputs)
    return PythonMethods(*(namespace[n] for n in PythonMethods._fields))
