"""Exception classes of :mod:`adcs_toolbox`.

Every error the toolbox raises on purpose is an instance of :class:`ADCSError` and also
of the built-in exception a caller would expect (``ValueError`` for a bad value,
``TypeError`` for a bad type), so ``except ValueError`` keeps working. This module
imports nothing, so every layer may import it.
"""

__all__ = [
    "ADCSError",
    "ValidationError",
    "ShapeError",
    "InputTypeError",
    "DiagramError",
    "UnconnectedInputError",
    "DuplicateSignalError",
    "AlgebraicLoopError",
    "SimulationError",
    "NonFiniteSignalError",
    "TuningError",
    "OutputPathError",
    "ResourceLimitError",
    "BackendError",
    "StepSizeWarning",
    "CacheWarning",
]


class ADCSError(Exception):
    """Base class of every error raised on purpose by :mod:`adcs_toolbox`."""


class ValidationError(ADCSError, ValueError):
    """A parameter has a value outside its allowed range or form."""


class ShapeError(ValidationError):
    """An array has a shape other than the one expected."""


class InputTypeError(ADCSError, TypeError):
    """A parameter has a type other than the one expected."""


class DiagramError(ADCSError, ValueError):
    """A block diagram cannot be wired as given."""


class UnconnectedInputError(DiagramError):
    """A required block input has no signal to read."""


class DuplicateSignalError(DiagramError):
    """Two outputs publish the same signal name, or two blocks share a name."""


class AlgebraicLoopError(DiagramError):
    """Direct feed-through blocks form a loop that has no state to break it."""


class SimulationError(ADCSError, RuntimeError):
    """A simulation could not continue."""


class NonFiniteSignalError(SimulationError, ValueError):
    """A NaN or infinity appeared in a block's output or state.

    Parameters
    ----------
    block : str
        Name of the block whose output or state is not finite.
    signal : str
        Name of the signal (``"<state>"`` for a state).
    runs : tuple of int
        Batch indices of the affected runs.
    time : float
        Simulation time at which it appeared, s.

    Attributes
    ----------
    block : str
        Name of the block whose output or state is not finite.
    signal : str
        Name of the signal (``"<state>"`` for a state).
    runs : tuple of int
        Batch indices of the affected runs.
    time : float
        Simulation time at which it appeared, in s.
    """

    def __init__(self, block: str, signal: str, runs: tuple, time: float) -> None:
        self.block = block
        self.signal = signal
        self.runs = tuple(int(r) for r in runs)
        self.time = float(time)
        shown = ", ".join(str(r) for r in self.runs[:10])
        more = "" if len(self.runs) <= 10 else f" and {len(self.runs) - 10} more"
        super().__init__(
            f"non-finite value in block {block!r}, signal {signal!r}, run(s) {shown}{more}, at t = {self.time:.6g} s"
        )


class TuningError(ADCSError, RuntimeError):
    """An optimiser (IPOPT) did not find acceptable controller gains.

    Parameters
    ----------
    message : str
        What failed and what to try.
    status : str, optional
        The solver's return status (default ``""``).

    Attributes
    ----------
    status : str
        The solver's return status (e.g. ``"Infeasible_Problem_Detected"``).
    """

    def __init__(self, message: str, status: str = "") -> None:
        self.status = status
        super().__init__(message)


class OutputPathError(ADCSError, OSError):
    """An output path cannot be written (read-only, full, not a folder, a folder where a file is meant).

    Raised before any work, naming the parameter or command-line flag that gave the path.
    """


class ResourceLimitError(ADCSError, MemoryError):
    """A simulation or Monte Carlo would need more memory than its budget.

    The message gives the estimate, the budget and what to change (``log_every``, ``log``,
    ``keep``, ``chunk_size``, ``batch`` or the budget itself).
    """


class BackendError(ADCSError, RuntimeError):
    """A parallel backend cannot be used (an unreachable Dask scheduler, a missing package)."""


class StepSizeWarning(UserWarning):
    """The integration step is too coarse for the body rate: ``|ω| dt`` above the documented limit."""


class CacheWarning(UserWarning):
    """A file of the compiled-code cache (``ADCS_TOOLBOX_ENGINE_CACHE``) was damaged or could not be used.

    The run goes on with code compiled anew (and the entry rewritten where the folder allows);
    the message names the file and what was done.
    """
