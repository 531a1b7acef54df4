"""The extended inverse's augmenting map on ``L² × Rᵖ``: the map (19), with joints held.

:class:`ManipulatorScaling` splits the coefficients of a
:class:`~endoik.manipulators.basis.ManipulatorBasis` into ``r`` coordinating ones
(those the extended inverse moves) and the quotient ones (the components of ``H``):

* a platform coefficient that is not coordinating is scaled by its input's constant,
  ``λ_ik / √(λ_i0² + ε)``, as in the paper's map (19);
* a joint that is not coordinating is held: ``H`` has the component ``x_j`` itself.

So the extended inverse keeps the held joints at their posture and the shape of the
platform's controls, and reaches the target with the constants of the platform's
inputs and the free joints.  Its kernel ``F`` is in closed form, so the closed-form
inverse ``F E⁻¹`` of eq. (26) applies on the product space.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import final

import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.validate import non_negative, number_leaf
from ..inverses.augmenting import DEFAULT_EPS, CoefficientSplit, coordinating_coefficients
from .basis import ManipulatorBasis

HELD = -1
"""``scale_by`` of a held joint: its component of ``H`` is not scaled."""


@final
class ManipulatorScaling(CoefficientSplit):
    """The map (19) on the platform's coefficients; the joints not freed are held.

    Build it with :meth:`create`.
    """

    eps: float

    def __post_init__(self):
        self.eps = number_leaf(self.eps, non_negative, "eps")

    @classmethod
    def create(
        cls,
        basis: ManipulatorBasis,
        n_outputs: int,
        free_joints: Sequence[int] = (),
        eps: float = DEFAULT_EPS,
    ) -> ManipulatorScaling:
        """The map for ``n_outputs`` task coordinates with the joints ``free_joints`` free.

        The platform takes the other ``n_outputs − len(free_joints)`` coordinating
        coefficients, chosen as the paper chooses them
        (:func:`~endoik.inverses.augmenting.coordinating_coefficients`: every input's
        constant first).
        """
        if not isinstance(basis, ManipulatorBasis):
            raise InputError("basis", "a ManipulatorBasis", type(basis).__name__)
        eps = non_negative(eps, "eps")
        free = tuple(int(j) for j in free_joints)
        if len(set(free)) != len(free) or any(not 0 <= j < basis.n_joints for j in free):
            raise InputError(
                "free_joints", f"distinct joint indices in [0, {basis.n_joints})", free
            )
        k = int(n_outputs) - len(free)
        m = basis.n_platform_inputs
        if k < m:
            raise InputError(
                "free_joints",
                f"at most {int(n_outputs) - m} free joints: the platform's {m} inputs each keep "
                f"their constant among the {n_outputs} coordinating coefficients",
                len(free),
            )
        platform = coordinating_coefficients(basis.platform, k)
        joints = tuple(basis.platform_size + j for j in free)
        coord = tuple(sorted(platform + joints))
        quotient = tuple(j for j in range(basis.size) if j not in coord)
        scale_by = []
        for j in quotient:
            if j >= basis.platform_size:
                scale_by.append(HELD)
            else:
                i = max(i for i in range(m) if basis.offset(i) <= j)
                scale_by.append(basis.offset(i))
        return cls(coord, quotient, tuple(scale_by), eps)

    def _scales(self, lam):
        index = np.array([max(c, 0) for c in self.scale_by], dtype=int)
        held = np.array([c == HELD for c in self.scale_by])
        c = lam[index]
        return jnp.where(held, 1.0, jnp.sqrt(c * c + self.eps)), c, held

    def __call__(self, lam):
        lam = jnp.asarray(lam)
        scale, _, _ = self._scales(lam)
        return lam[np.array(self.quotient, dtype=int)] / scale

    def kernel(self, lam):
        """``F`` with ``DH F = 0``: as in eq. (23) for the platform; zero rows for held joints."""
        lam = jnp.asarray(lam)
        p, r = lam.shape[-1], len(self.coordinating)
        F = jnp.zeros((p, r)).at[np.array(self.coordinating), np.arange(r)].set(1.0)
        col_of = {c: j for j, c in enumerate(self.coordinating)}
        scaled = [k for k, c in enumerate(self.scale_by) if c != HELD]
        if not scaled:
            return F
        rows = np.array([self.quotient[k] for k in scaled], dtype=int)
        by = np.array([self.scale_by[k] for k in scaled], dtype=int)
        cols = np.array([col_of[c] for c in by], dtype=int)
        c = lam[by]
        return F.at[rows, cols].set(c * lam[rows] / (c * c + self.eps))


def free_joints_at(problem, lam, count: int) -> tuple[int, ...]:
    """The ``count`` joints that best complement the platform's coordinating directions at
    ``λ``: QR with column pivoting on the joint columns of ``J``, projected off the span of
    the platform's coordinating columns (so the closed form's ``E`` is far from singular)."""
    import scipy.linalg

    from ..model import kinematics

    basis = problem.basis
    if count <= 0:
        return ()
    J = np.asarray(kinematics.jacobian(problem, jnp.asarray(lam)))
    r = J.shape[0]
    platform = np.asarray(coordinating_coefficients(basis.platform, r - count))
    P = J[:, platform]
    Q, _ = np.linalg.qr(P)
    joints = J[:, basis.joint_slice]
    residual = joints - Q @ (Q.T @ joints)
    _, _, order = scipy.linalg.qr(residual, pivoting=True, mode="economic")
    return tuple(sorted(int(j) for j in order[:count]))
