"""What a simulation's logs and states take in memory, and which signals it logs."""

from __future__ import annotations

import math
from collections.abc import Sequence

from adcs_toolbox.core.validation import memory_budget_bytes
from adcs_toolbox.errors import ValidationError
from adcs_toolbox.sim.diagram import Diagram

__all__ = ["estimate_memory_bytes", "logged_signals", "draw_bytes", "draw_chunk", "COMPILED_DRAW_BYTES"]

COMPILED_DRAW_BYTES = 512 * 2**20
"""The compiled loop draws its random numbers (:class:`~adcs_toolbox.sim.Draw`) ahead for as many runs at a time
as keep them under this many bytes (and half the memory budget): a larger batch runs in chunks of runs, the same
numbers (each run's own streams)."""


def _port_floats(port) -> int:
    return math.prod(port.shape)


def estimate_memory_bytes(diagram: Diagram, n_samples: int, batch: int, log: Sequence[str] | None = None) -> int:
    """Bytes a simulation allocates: its logs, plus twice the states and one step's outputs.

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    n_samples : int
        Logged samples per run (``n_steps / log_every + 1``).
    batch : int
        Runs simulated together.
    log : sequence of str, optional
        The logged signals (default every output).

    Returns
    -------
    int
        Bytes (float64 everywhere): the log buffers exactly, the rest as an upper estimate.
    """
    wanted = logged_signals(diagram, log)
    logged = step = states = 0
    for block in diagram.blocks:
        states += block.n_states
        for port in block.outputs:
            size = _port_floats(port)
            step += size
            if f"{block.name}.{port.name}" in wanted:
                logged += size
    return 8 * batch * (logged * n_samples + 2 * (states + step))


def logged_signals(diagram: Diagram, log: Sequence[str] | str | None) -> set:
    """The qualified names (``"block.port"``) of the signals ``log`` names (default: every output).

    Parameters
    ----------
    diagram : Diagram
        The wired blocks.
    log : sequence of str, str or None
        Qualified or bare signal names.

    Returns
    -------
    set of str
    """
    every = set(diagram.signal_names())
    if log is None:
        return every
    if isinstance(log, str):
        log = [log]
    aliases = diagram.aliases()
    wanted = set()
    for name in log:
        key = name if name in every else aliases.get(name)
        if key is None:
            raise ValidationError(
                f"`log` names signal {name!r}, which the diagram does not output; "
                f"signals are {', '.join(sorted(every))}."
            )
        wanted.add(key)
    return wanted


def draw_bytes(diagram: Diagram, specs: list, batch: int, n_steps: int, dt: float) -> int:
    """Peak bytes of the random numbers the compiled loop draws before it starts (:class:`~.block.Draw`):
    three times the numbers (the generators' stream, its scaled copy and the rows handed to the loop).

    Parameters
    ----------
    diagram : Diagram
        The diagram.
    specs : list
        Each block's compiled specification (its ``draws``), in the diagram's order.
    batch, n_steps : int
        Runs and steps of ``dt``.
    dt : float
        Step, s.

    Returns
    -------
    int
        Bytes.
    """
    total = 0
    for block, spec in zip(diagram.blocks, specs):
        samples = n_steps // sample_ticks(block, dt) + 1
        total += sum(8 * batch * samples * math.prod(d.tail) for d in spec.draws if d.kind != "constant")
    return 3 * total


def draw_chunk(diagram: Diagram, specs: list, batch: int, n_steps: int, dt: float, memory_budget=None) -> int:
    """Runs whose random numbers the compiled loop draws ahead at once.

    Parameters
    ----------
    diagram, specs, batch, n_steps, dt
        As :func:`draw_bytes`.
    memory_budget : float, optional
        The simulation's memory budget, bytes (default as :func:`~adcs_toolbox.sim.simulate`'s).

    Returns
    -------
    int
        ``batch``, or as many runs (at least one) as keep :func:`draw_bytes` under
        :data:`COMPILED_DRAW_BYTES` and half the memory budget.
    """
    per_run = draw_bytes(diagram, specs, 1, n_steps, dt)
    if per_run * batch <= COMPILED_DRAW_BYTES / 2:  # far under the limit: the budget need not be read
        return batch
    budget = memory_budget_bytes(memory_budget)
    room = COMPILED_DRAW_BYTES if budget is None else min(COMPILED_DRAW_BYTES, budget / 2)
    return max(1, min(batch, int(room // per_run)))


def sample_ticks(block, dt: float) -> int:
    """Steps of ``dt`` between two samples of ``block`` (1 for a continuous or every-step block).

    Parameters
    ----------
    block : Block
        The block (its ``sample_time``, s, and ``continuous``).
    dt : float
        The engine's step, s.

    Returns
    -------
    int

    Raises
    ------
    ValidationError
        If the sample time is not a whole multiple of ``dt``.
    """
    if block.sample_time is None or block.continuous:
        return 1
    ratio = block.sample_time / dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValidationError(
            f"Block {block.name!r} has sample_time {block.sample_time!r} s, which is not a "
            f"whole multiple of dt = {dt!r} s."
        )
    return n
