"""The fitted ANFIS models of a reproduction folder (``anfis_<name>.npz``)."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from adcs_toolbox.anfis.model import ANFISRegressor

__all__ = ["MODEL_NAMES", "model_path", "load_models"]

MODEL_NAMES = ("controller", "observer", "integrated")


def model_path(folder: str | PathLike, name: str) -> Path:
    """Where a reproduction keeps one fitted model.

    Parameters
    ----------
    folder : path-like
        The reproduction folder.
    name : {"controller", "observer", "integrated"}
        The model.

    Returns
    -------
    pathlib.Path
        ``folder / f"anfis_{name}.npz"``.
    """
    return Path(folder) / f"anfis_{name}.npz"


def load_models(folder: str | PathLike) -> dict:
    """The three fitted ANFIS models of a reproduction folder.

    Parameters
    ----------
    folder : path-like
        A folder written by ``adcs-toolbox reproduce``.

    Returns
    -------
    dict
        ``{"controller": ..., "observer": ..., "integrated": ...}`` of ANFISRegressor.
    """
    return {name: ANFISRegressor.load(model_path(folder, name)) for name in MODEL_NAMES}
