"""Core: the validated attitude API (over the private kernels of ``core._kernels``), validation helpers,
seeded batch RNG, atomic I/O and the fixed-step integrator; numpy, scipy and numba only."""

from adcs_toolbox.core import attitude, integrators, io, rng, validation

__all__ = ["attitude", "integrators", "io", "rng", "validation"]
