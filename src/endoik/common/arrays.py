"""Which array library a function computes with: NumPy for NumPy inputs, JAX otherwise."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np


def array_module(x):
    """NumPy for NumPy arrays and Python numbers (a few flops need no call into XLA),
    ``jax.numpy`` otherwise (JAX arrays and tracers)."""
    return np if isinstance(x, (np.ndarray, np.generic, float, int)) else jnp
