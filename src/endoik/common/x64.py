"""Double precision for JAX.

endoik's numerics need float64: the tolerances of the paper (1e-6 on the task
error, ε = 1e-6 in the augmenting map) are lost in float32.  JAX defaults to
float32, so every public entry point calls :func:`enable_x64` first.  Nothing
happens at import time.
"""

from __future__ import annotations


def enable_x64() -> None:
    """Switch JAX to float64 (idempotent)."""
    import jax

    if not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
