"""General-purpose blocks: a constant source, a block from a Python function, a fitted regression model."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from adcs_toolbox.core.validation import as_array
from adcs_toolbox.errors import InputTypeError, ShapeError
from adcs_toolbox.sim.block import Block, Port, batch_parameter

__all__ = ["Constant", "FunctionBlock", "RegressorBlock"]


class Constant(Block):
    """A source that outputs the same value at every step.

    Parameters
    ----------
    name : str
        Block name.
    signal : str
        Output port (and signal) name.
    value : array_like
        The value, of shape ``shape`` (one for all runs) or ``(B, *shape)`` (one per run).
    shape : tuple of int, optional
        Shape of one run's value; default ``value``'s shape (a 2-D ``value`` is read as
        one row per run).
    unit : str, optional
        Unit of the value.
    """

    feedthrough = False

    def __init__(self, name: str, signal: str, value, *, shape: tuple | None = None, unit: str = "-"):
        super().__init__(name)
        arr = as_array(value, "value")
        if shape is None:
            shape = arr.shape[1:] if arr.ndim >= 2 else arr.shape
        shape = tuple(shape)
        if arr.shape != shape and arr.shape[1:] != shape:
            raise ShapeError(f"Expected `value` to have shape {shape} or (B, *{shape}), got {arr.shape}.")
        self.value = arr if arr.shape != shape else arr[None]
        self.outputs = (Port(signal, shape, unit, "constant value"),)

    def output(self, t, x, u):
        batch = x.shape[0]
        return {
            self.outputs[0].name: np.broadcast_to(
                batch_parameter(self.value, "value", batch), (batch, *self.outputs[0].shape)
            )
        }


class FunctionBlock(Block):
    """A stateless feed-through block computed by a Python function.

    Parameters
    ----------
    name : str
        Block name.
    func : callable
        ``func(t, **inputs) -> dict`` of output arrays ``(B, *shape)``, with ``t`` in s
        and each input an array ``(B, *shape)``; it must be batched.
    inputs, outputs : sequence of Port
        The ports.
    """

    def __init__(self, name: str, func: Callable, inputs: Sequence[Port], outputs: Sequence[Port]):
        super().__init__(name)
        if not callable(func):
            raise InputTypeError(f"Expected `func` to be callable, got {type(func).__name__}.")
        self.func = func
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray]) -> dict:
        y = self.func(t, **u)
        out = {}
        batch = x.shape[0]
        for port in self.outputs:
            if not isinstance(y, Mapping) or port.name not in y:
                raise InputTypeError(f"Function of block {self.name!r} must return a dict with key {port.name!r}.")
            arr = np.asarray(y[port.name], dtype=float)
            try:
                out[port.name] = np.broadcast_to(arr, (batch, *port.shape))
            except ValueError as exc:
                raise ShapeError(
                    f"Function of block {self.name!r} returned {port.name!r} of shape {arr.shape}, "
                    f"expected {(batch, *port.shape)}."
                ) from exc
        return out


class RegressorBlock(Block):
    """A fitted regression model (e.g. an ANFIS) as a stateless feed-through block.

    The input signals are flattened and concatenated in port order into one feature
    row per run, scaled, passed to ``model.predict`` (one call per step for the whole
    batch), unscaled, optionally clipped, and split into the output ports.

    Parameters
    ----------
    name : str
        Block name.
    model : object
        Anything with ``predict(X (B, n_features)) -> (B,) or (B, n_outputs)``, e.g. a
        fitted :class:`adcs_toolbox.anfis.ANFISRegressor` or a scikit-learn pipeline.
    inputs, outputs : sequence of Port
        Signals read and written; their sizes must add up to the model's feature and
        output counts.
    input_scale, output_scale : array_like, optional
        Features are divided by ``input_scale`` before ``predict`` and predictions
        multiplied by ``output_scale`` after (default 1).
    clip : float, optional
        Symmetric limit on the outputs (e.g. a torque limit, N·m).
    """

    def __init__(
        self,
        name: str,
        model,
        inputs: Sequence[Port],
        outputs: Sequence[Port],
        *,
        input_scale=None,
        output_scale=None,
        clip: float | None = None,
    ):
        super().__init__(name)
        if not callable(getattr(model, "predict", None)):
            raise InputTypeError(f"Expected `model` to have a predict() method, got {type(model).__name__}.")
        self.model = model
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        n_in = sum(p.size for p in self.inputs)
        n_out = sum(p.size for p in self.outputs)
        expected = getattr(model, "n_features_in_", n_in)
        if expected != n_in:
            raise ShapeError(f"Model expects {expected} features; the input ports give {n_in}.")
        self.input_scale = (
            np.ones(n_in)
            if input_scale is None
            else np.broadcast_to(as_array(input_scale, "input_scale"), (n_in,)).copy()
        )
        self.output_scale = (
            np.ones(n_out)
            if output_scale is None
            else np.broadcast_to(as_array(output_scale, "output_scale"), (n_out,)).copy()
        )
        if np.any(self.input_scale == 0):
            raise ShapeError("Expected `input_scale` to be non-zero.")
        self.clip = None if clip is None else float(clip)
        self._n_out = n_out

    def output(self, t: float, x: np.ndarray, u: Mapping[str, np.ndarray]) -> dict:
        batch = x.shape[0]
        features = np.concatenate([u[p.name].reshape(batch, -1) for p in self.inputs], axis=1) / self.input_scale
        pred = np.asarray(self.model.predict(features), dtype=float).reshape(batch, self._n_out) * self.output_scale
        if self.clip is not None:
            pred = np.clip(pred, -self.clip, self.clip)
        out, start = {}, 0
        for port in self.outputs:
            out[port.name] = pred[:, start : start + port.size].reshape(batch, *port.shape)
            start += port.size
        return out
