"""PID gains of the quaternion-feedback law, as a small frozen value that saves to JSON."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from adcs_toolbox.core.io import write_text_atomic
from adcs_toolbox.core.validation import as_array, nonnegative_float, positive_float
from adcs_toolbox.errors import InputTypeError, ValidationError

__all__ = ["PIDGains"]

FORMAT = "adcs_toolbox.PIDGains"
VERSION = 1


_KEYS = ("format", "version", "kp", "kd", "kq", "kw")


def _distinct_keys(pairs: list) -> dict:
    """A JSON object's pairs as a dict, refusing a key given twice (``json`` keeps the last silently)."""
    keys = [key for key, _ in pairs]
    repeated = sorted({key for key in keys if keys.count(key) > 1})
    if repeated:
        raise ValidationError(f"key(s) {repeated} given more than once.")
    return dict(pairs)


def _no_constant(name: str) -> float:
    """Refuse ``NaN``/``Infinity``, which strict JSON does not have."""
    raise ValidationError(f"{name} is not a JSON number (gains must be finite).")


def _gain(value: ArrayLike, name: str) -> np.ndarray:
    arr = (
        np.broadcast_to(as_array(value, name), (3,)).copy() if np.ndim(value) == 0 else as_array(value, name, tail=(3,))
    )
    if arr.shape != (3,):
        raise ValidationError(f"Expected `{name}` to be a scalar or a 3-vector (per axis), got shape {arr.shape}.")
    if np.any(arr < 0):
        raise ValidationError(f"Expected `{name}` >= 0 on every axis (the law's sign is fixed), got {arr.tolist()}.")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class PIDGains:
    """Per-axis gains of ``M_c = -(K_p q_e + K_d ω + K_q ∫q_e dt + K_ω ∫ω dt)``.

    Parameters
    ----------
    kp : array_like, shape (3,) or scalar
        Proportional gain on the error-quaternion vector part, N·m.
    kd : array_like, shape (3,) or scalar
        Derivative (rate) gain, N·m·s/rad.
    kq : array_like, shape (3,) or scalar
        Gain on the integral of the quaternion error, N·m/s. Default 0.
    kw : array_like, shape (3,) or scalar
        Gain on the integral of the rate (i.e. on the attitude change), N·m/rad. Default 0.

    Notes
    -----
    All gains are non-negative; the minus sign of the law makes the torque oppose the
    error (the paper's Eq. 9 prints it without the sign, see the errata).
    """

    kp: np.ndarray
    kd: np.ndarray
    kq: np.ndarray = field(default_factory=lambda: np.zeros(3))
    kw: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "kq", "kw"):
            object.__setattr__(self, name, _gain(getattr(self, name), name))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PIDGains) and all(
            np.array_equal(getattr(self, n), getattr(other, n)) for n in ("kp", "kd", "kq", "kw")
        )

    __hash__ = None  # type: ignore[assignment]  # compared by value over arrays, which do not hash

    @classmethod
    def from_natural_frequency(cls, inertia: ArrayLike, omega_n: float, zeta: float) -> PIDGains:
        """PD gains that place each linearised axis at ``ω_n`` (rad/s) and damping ``ζ``.

        With ``θ ≈ 2 q_e``, an axis obeys ``I θ'' + K_d θ' + (K_p / 2) θ = 0``, so
        ``K_p = 2 I ω_n²`` and ``K_d = 2 ζ ω_n I``.

        Parameters
        ----------
        inertia : array_like, shape (3,)
            Principal moments, kg·m².
        omega_n : float
            Natural frequency, rad/s.
        zeta : float
            Damping ratio (dimensionless).

        Returns
        -------
        PIDGains
            ``kp`` in N·m, ``kd`` in N·m·s/rad; no integral gains.

        Raises
        ------
        ValidationError
            If a moment is not > 0, ``omega_n`` is not > 0 or ``zeta`` is not >= 0 (each by name).
        InputTypeError
            If ``inertia`` is not numeric or ``omega_n``/``zeta`` is not a real number.
        """
        moments = as_array(inertia, "inertia", tail=(3,))
        if not np.all(moments > 0):
            raise ValidationError(f"Expected `inertia` to be 3 principal moments > 0 kg·m², got {moments.tolist()}.")
        omega_n = positive_float(omega_n, "omega_n")
        zeta = nonnegative_float(zeta, "zeta")
        return cls(kp=2.0 * moments * omega_n**2, kd=2.0 * zeta * omega_n * moments)

    def to_dict(self) -> dict:
        """JSON-ready dict with a format name and version.

        Returns
        -------
        dict
            ``format``, ``version`` and the four gains as lists.
        """
        return {
            "format": FORMAT,
            "version": VERSION,
            **{n: getattr(self, n).tolist() for n in ("kp", "kd", "kq", "kw")},
        }

    @classmethod
    def from_dict(cls, data: object) -> PIDGains:
        """Rebuild gains from :meth:`to_dict` output, refusing foreign or newer data.

        Parameters
        ----------
        data : dict
            A document written by :meth:`to_dict`.

        Returns
        -------
        PIDGains

        Raises
        ------
        ValidationError
            If ``data`` is not a PID gains document of this format version.
        """
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValidationError(f"Not a PID gains document (expected format {FORMAT!r}).")
        version = data.get("version")
        if isinstance(version, bool) or version != VERSION:
            raise ValidationError(
                f"PID gains format version {data.get('version')!r} is not supported (expected {VERSION})."
            )
        missing = [n for n in ("kp", "kd", "kq", "kw") if n not in data]
        if missing:
            raise ValidationError(f"PID gains document lacks {', '.join(missing)}.")
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ValidationError(f"Unknown key(s) {unknown} in the PID gains document; known: {list(_KEYS)}.")
        return cls(**{n: data[n] for n in ("kp", "kd", "kq", "kw")})

    def save(self, path: str | os.PathLike) -> Path:
        """Write the gains to a JSON file (atomically).

        Parameters
        ----------
        path : str or os.PathLike
            Destination file.

        Returns
        -------
        pathlib.Path
            The path written.
        """
        return write_text_atomic(path, json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def load(cls, path: str | os.PathLike) -> PIDGains:
        """Read gains written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
            A file written by :meth:`save`.

        Returns
        -------
        PIDGains

        Raises
        ------
        ValidationError
            If the file cannot be read or is not a PID gains document.
        """
        try:
            text = Path(path).read_text(encoding="utf-8-sig")  # a byte-order mark is skipped
            data = json.loads(text, object_pairs_hook=_distinct_keys, parse_constant=_no_constant)
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
            raise ValidationError(f"Cannot read PID gains file {str(path)!r}: {exc}") from exc
        except ValidationError as exc:
            raise ValidationError(f"PID gains file {str(path)!r}: {exc}") from None
        try:
            return cls.from_dict(data)
        except (ValidationError, InputTypeError) as exc:
            raise type(exc)(f"PID gains file {str(path)!r}: {exc}") from None
