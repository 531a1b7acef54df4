"""Performance measures of a mobile manipulator at a configuration (Zadarnowska & Tchoń).

With the Jacobian ``J`` of ``K(u, x)`` in coefficient coordinates and the product
metric ``M`` (:class:`~endoik.manipulators.basis.ManipulatorBasis`), the
manipulability matrix is ``J M⁻¹ Jᵀ``: the image of the unit ball of ``L² × Rᵖ``
under the Jacobian is the ellipsoid ``ηᵀ (J M⁻¹ Jᵀ)⁻¹ η ≤ 1``.  Its measures:

* the manipulability ``det(J M⁻¹ Jᵀ)^{1/2}``, the ellipsoid's volume up to a
  constant (zero at a singular configuration);
* the condition number ``√(σ_max/σ_min)`` of ``J M⁻¹ Jᵀ``, the ratio of the ellipsoid's
  longest and shortest axes (one is isotropic).

For ``M = I`` they are the classical ``det(J Jᵀ)^{1/2}`` and ``cond(J)``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..model import kinematics, metric


class Measures(NamedTuple):
    manipulability: jax.Array
    condition: jax.Array


def measures(problem, lam) -> Measures:
    """The manipulability and the condition number at ``λ`` (one unbatched problem)."""
    J = kinematics.jacobian(problem, jnp.asarray(lam))
    return measures_of_jacobian(problem.basis, J)


def measures_of_jacobian(basis, J) -> Measures:
    """:class:`Measures` of a Jacobian ``J`` in the metric of ``basis``."""
    W = metric.times_inverse(basis, J) @ J.T
    evals = jnp.linalg.eigvalsh(W)
    lo = jnp.maximum(evals[0], 0.0)
    manip = jnp.sqrt(jnp.prod(jnp.maximum(evals, 0.0)))
    cond = jnp.where(lo > 0, jnp.sqrt(evals[-1] / jnp.where(lo > 0, lo, 1.0)), jnp.inf)
    return Measures(manip, cond)


def as_dict(m: Measures) -> dict:
    return {
        "manipulability": float(np.asarray(m.manipulability)),
        "condition": float(np.asarray(m.condition)),
    }
