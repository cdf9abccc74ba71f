"""Seeded, batch-aware random streams.

Every run of a batch draws from its own stream, derived from ``(seed, stream name, run
index)``. A run therefore gets the same numbers whatever the batch it is simulated in,
whatever the chunking of a Monte Carlo and whatever the order of the blocks in a diagram.
Draws are buffered (one, two, four, ... up to a few hundred at a time, per kind and shape)
so that a batch of B runs costs B generator calls per buffer, not per step.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence

import numpy as np

from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["BatchGenerator", "stream_key"]

_BUFFER_NUMBERS = 768  # at most this many numbers per run are taken from a generator at once


def _buffer_depth(refills: int, tail: tuple) -> int:
    """Draws buffered by the ``refills``-th refill of a key: 1, 2, 4, ... up to ~768 numbers.

    Growing from one draw keeps one-off draws (a Monte Carlo's dispersions) from filling a
    deep buffer; the policy depends only on the key's draw count, never on the batch, so
    a run's numbers stay the same whatever batch or chunk it is simulated in.
    """
    return min(2**refills, max(1, _BUFFER_NUMBERS // max(1, int(np.prod(tail)))))


def stream_key(name: str) -> int:
    """A stable 32-bit integer for a stream name (CRC-32 of its UTF-8 bytes).

    Parameters
    ----------
    name : str
        Stream name (a block's name).

    Returns
    -------
    int
        CRC-32 of ``name``, in [0, 2³²).
    """
    return zlib.crc32(name.encode("utf-8"))


class BatchGenerator:
    """Independent random streams for a batch of runs.

    Parameters
    ----------
    seed : int
        Non-negative master seed of the simulation.
    stream : str
        Name of the stream (a block's name), so that blocks draw independent numbers.
    runs : sequence of int
        Global index of each run in the batch (``range(B)`` for a plain simulation; a
        Monte Carlo chunk passes its own slice of run indices).

    Notes
    -----
    Run ``r`` of stream ``s`` uses ``numpy.random.SeedSequence(seed, spawn_key=(crc32(s),
    r))`` with numpy's default bit generator (PCG64), so streams are reproducible across
    machines and numpy versions that keep PCG64's output stable.
    """

    def __init__(self, seed: int, stream: str, runs: Sequence[int]) -> None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputTypeError(f"Expected `seed` to be a non-negative integer, got {seed!r}.")
        runs = [int(r) for r in runs]
        if not runs:
            raise ValidationError("Expected `runs` to hold at least one run index, got none.")
        self._seed, self._key, self._runs = int(seed), stream_key(stream), runs
        self._gens: list | None = None  # made at the first draw: blocks that never draw pay nothing
        self._buffers: dict[tuple, list] = {}

    @property
    def batch(self) -> int:
        """Number of runs B."""
        return len(self._runs)

    def subset(self, start: int, stop: int) -> BatchGenerator:
        """The streams of the runs ``start : stop`` of the batch, where they stand now.

        The subset shares those runs' generators and their buffered draws, so that its draws are
        the numbers the whole batch would give those runs (a run's stream is its own); the batch's
        own draws of those runs are not to be used afterwards (they would continue the same
        generators). The compiled engine draws a large batch's noise this way, a chunk of runs at
        a time.

        Parameters
        ----------
        start, stop : int
            Rows of the batch, ``0 <= start < stop <= B``.

        Returns
        -------
        BatchGenerator
        """
        if not 0 <= start < stop <= self.batch:
            raise ValidationError(f"Expected 0 <= start < stop <= {self.batch}, got start={start}, stop={stop}.")
        part = BatchGenerator.__new__(BatchGenerator)
        part._seed, part._key, part._runs = self._seed, self._key, self._runs[start:stop]
        part._gens = self._generators()[start:stop]
        part._buffers = {key: [slot[0][:, start:stop], slot[1], slot[2]] for key, slot in self._buffers.items()}
        return part

    def _generators(self) -> list:
        if self._gens is None:
            self._gens = [
                np.random.Generator(np.random.PCG64(np.random.SeedSequence(self._seed, spawn_key=(self._key, r))))
                for r in self._runs
            ]
        return self._gens

    def _draw(self, kind: str, tail: tuple, scale: float = 1.0) -> np.ndarray:
        key = (kind, tail, scale)
        slot = self._buffers.get(key)
        if slot is None or slot[1] >= slot[0].shape[0]:
            refills = 0 if slot is None else slot[2] + 1
            depth = _buffer_depth(refills, tail)
            # a fresh buffer each time: earlier draws are views that blocks may still hold
            runs_first = np.empty((self.batch, depth, *tail))
            for row, g in zip(runs_first, self._generators()):  # each run's stream fills its own row
                if kind == "normal":
                    g.standard_normal(out=row)
                else:
                    g.random(out=row)
            # stored draw-major, so that every draw is one contiguous (B, *tail) block:
            # arithmetic on the strided run-major views cost more than this one copy
            draw_major = np.empty((depth, self.batch, *tail))
            np.multiply(np.swapaxes(runs_first, 0, 1), scale, out=draw_major)  # scaled once per buffer
            slot = [draw_major, 0, refills]
            self._buffers[key] = slot
        out = slot[0][slot[1]]  # a view: no copy per draw
        slot[1] += 1
        return out

    def draw_rounds(self, calls: Sequence[tuple], counts: Sequence[int]) -> list:
        """Many draws at once, the same numbers as the calls of :meth:`normal` / :meth:`uniform` they stand for.

        Round ``r`` makes, in order, every call ``j`` with ``r < counts[j]`` (a block's
        ``output`` draws at each sample, then its ``update`` draws). The numbers, the
        buffers' refills and each run's stream are those of making the calls one by one,
        but each run's generator fills whole blocks at once, and no per-call array is made.

        Parameters
        ----------
        calls : sequence of (str, tuple, float)
            ``(kind, tail, scale)``: ``"normal"`` (``normal(tail, scale)``) or ``"uniform"``
            (``uniform(tail)`` on [0, 1), ``scale`` ignored).
        counts : sequence of int
            How many times each call is made.

        Returns
        -------
        list of numpy.ndarray
            One array per call, ``(counts[j], B, *tail)``: its draws in order.
        """
        keys = [(kind, tuple(tail), float(scale) if kind == "normal" else 1.0) for kind, tail, scale in calls]
        where: list = [None] * len(keys)
        state = {}  # key -> [left in its buffer, refills, numbers taken, new numbers]
        events: list = []  # the refills, (round, call, key, depth)
        for key in dict.fromkeys(keys):
            state[key] = self._plan_key(key, [j for j, k in enumerate(keys) if k == key], counts, where, events)
        order = [(key, depth) for _, _, key, depth in sorted(events, key=lambda e: (e[0], e[1]))]
        fresh = self._fill(order)
        sequences = {}
        for key, st in state.items():
            slot = self._buffers.get(key)
            parts = [] if slot is None else [slot[0][slot[1] :]]
            if key in fresh:
                scaled = np.empty((st[3], self.batch, *key[1]))
                np.multiply(np.swapaxes(fresh[key], 0, 1), key[2], out=scaled)  # as the buffers scale once
                parts.append(scaled)
                depth = next(d for k, d in reversed(order) if k == key)
                # the last buffer, as left (a copy: a view would keep every draw alive)
                self._buffers[key] = [scaled[st[3] - depth :].copy(), depth - st[0], st[1]]
            elif slot is not None:
                slot[1] += st[2]
            sequences[key] = np.concatenate(parts) if len(parts) > 1 else (parts[0] if parts else None)
        empty = [np.empty((0, self.batch, *key[1])) for key in keys]
        return [e if (seq := sequences[key]) is None else seq[idx] for key, idx, e in zip(keys, where, empty)]

    def _plan_key(self, key: tuple, calls: list, counts: Sequence[int], where: list, events: list) -> list:
        """Where the draws of the ``calls`` sharing ``key`` fall in its sequence, and when its buffer refills.

        In round ``r`` the active calls (``r < counts[j]``) take the key's next numbers in call
        order, so the index of call ``j``'s draw in round ``r`` is the draws of the earlier
        rounds plus those of the earlier active calls of that round. Each refill is appended
        to ``events`` as ``(round, call, key, depth)``, the draw that needs it.

        Returns
        -------
        list
            ``[left in the buffer, refills, numbers taken, new numbers]`` after the draws.
        """
        n_calls = np.array([counts[j] for j in calls], dtype=np.int64)
        rounds = np.arange(max(counts, default=0))
        active = rounds[None, :] < n_calls[:, None]  # (calls, rounds)
        per_round = active.sum(axis=0)
        index = (np.cumsum(per_round) - per_round)[None, :] + np.cumsum(active, axis=0) - active
        taken = int(per_round.sum())
        draw_round, draw_call = np.empty(taken, np.int64), np.empty(taken, np.int64)
        for a, j in enumerate(calls):
            where[j] = index[a, : counts[j]]
            draw_round[where[j]], draw_call[where[j]] = rounds[: counts[j]], j
        slot = self._buffers.get(key)
        left, refills = (0, -1) if slot is None else (slot[0].shape[0] - slot[1], slot[2])
        position, new = left, 0  # the sequence index of the next refill
        while position < taken:
            refills += 1
            depth = _buffer_depth(refills, key[1])
            events.append((int(draw_round[position]), int(draw_call[position]), key, depth))
            position, new = position + depth, new + depth
        return [position - taken, refills, taken, new]

    def _fill(self, order: list) -> dict:
        """Each key's new numbers ``(B, n, *tail)`` for the refills ``order`` ((key, depth), in each run's order).

        A run's generator makes its numbers one after another whatever the calls, so the
        refills of one kind that follow each other are one call per run (a normal of any
        scale is a standard normal before it is scaled).
        """
        spans: dict = {}  # key -> list of column ranges in a run's stream
        groups: list = []  # [kind, start, stop] of consecutive refills of one kind
        total = 0
        for key, depth in order:
            size = depth * int(np.prod(key[1]))
            spans.setdefault(key, []).append(np.arange(total, total + size))
            if groups and groups[-1][0] == key[0]:
                groups[-1][2] += size
            else:
                groups.append([key[0], total, total + size])
            total += size
        stream = np.empty((self.batch, total))
        for row, g in enumerate(self._generators() if order else ()):
            for kind, start, stop in groups:
                out = stream[row, start:stop]
                g.standard_normal(out=out) if kind == "normal" else g.random(out=out)
        return {key: stream[:, np.concatenate(cols)].reshape(self.batch, -1, *key[1]) for key, cols in spans.items()}

    def standard_normal(self, tail: tuple = ()) -> np.ndarray:
        """Draw ``N(0, 1)`` samples of shape ``(B, *tail)``, one row per run.

        Parameters
        ----------
        tail : tuple of int, optional
            Shape of one run's draw (default ``()``: one number per run).

        Returns
        -------
        numpy.ndarray, shape (B, *tail)
            Dimensionless samples (a view into the buffer: do not write to it).
        """
        return self.normal(tail)

    def normal(self, tail: tuple = (), scale: float = 1.0) -> np.ndarray:
        """Draw ``N(0, scale²)`` samples of shape ``(B, *tail)``, one row per run.

        Each ``scale`` has its own buffer (scaled once per refill): a block that draws
        with two scales consumes its stream in a different order than with one, so keep
        a block's scales fixed over a simulation, as its parameters are.

        Parameters
        ----------
        tail : tuple of int, optional
            Shape of one run's draw (default ``()``: one number per run).
        scale : float, optional
            Standard deviation, in the unit of the samples (default 1).

        Returns
        -------
        numpy.ndarray, shape (B, *tail)
            Samples in the unit of ``scale`` (a view into the buffer: do not write to it).
        """
        return self._draw("normal", tuple(tail), float(scale))

    def uniform(self, tail: tuple = (), low: float = 0.0, high: float | np.ndarray = 1.0) -> np.ndarray:
        """Draw uniform samples on ``[low, high)`` of shape ``(B, *tail)``.

        Parameters
        ----------
        tail : tuple of int, optional
            Shape of one run's draw (default ``()``: one number per run).
        low : float, optional
            Lower bound, in the unit of the samples (default 0).
        high : float or numpy.ndarray, optional
            Upper bound (default 1); an array broadcasts against ``(B, *tail)``.

        Returns
        -------
        numpy.ndarray, shape (B, *tail)
            Samples in the unit of ``low`` and ``high``.
        """
        return low + (np.asarray(high) - low) * self._draw("uniform", tuple(tail))
