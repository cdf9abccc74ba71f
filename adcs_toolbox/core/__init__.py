"""Core kernels: attitude mathematics, validation helpers, seeded batch RNG, and the compiled-kernel switch."""

from adcs_toolbox.core import attitude, compiled, integrators, io, rng, validation

__all__ = ["attitude", "compiled", "integrators", "io", "rng", "validation"]
