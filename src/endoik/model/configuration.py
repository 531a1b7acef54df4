"""A starting configuration ``λ0`` of a system in a basis of its controls."""

from __future__ import annotations

import numpy as np

from .systems import ControlSystem


def initial_configuration(system: ControlSystem, basis) -> np.ndarray:
    """A starting configuration ``λ0`` for ``system`` in ``basis``.

    The system's own ``default_lam0`` when its basis matches; for a larger or
    smaller basis, its coefficients input by input (leading functions kept,
    new ones zero).  A system with no default gets a generic regular guess:
    the first input a constant 1 with a ripple, the others small and mixed.
    """
    sizes = basis.sizes
    default = system.default_lam0
    if default is not None and system.default_harmonics is not None:
        old = tuple(1 + 2 * h for h in system.default_harmonics)
        if len(old) == len(sizes) and sum(old) == len(default):
            lam = []
            for i, (s_old, s_new) in enumerate(zip(old, sizes, strict=True)):
                block = list(default[sum(old[:i]) : sum(old[:i]) + s_old])[:s_new]
                lam.extend(block + [0.0] * (s_new - len(block)))
            return np.array(lam)
    lam = []
    for i, s in enumerate(sizes):
        k = np.arange(s)
        block = 0.1 * (-1.0) ** k / (k + 1.0) * (1.0 if i == 0 else 0.5)
        block[0] = 1.0 if i == 0 else 0.1
        lam.extend(block.tolist())
    return np.array(lam)
