"""The endogenous configuration space of a mobile manipulator, ``L²_m[0, T] × R^p``.

A configuration is the pair ``(u(·), x)``: the platform's controls and the arm's
joint positions.  In coefficient coordinates it is one vector
``λ = (λ_u, x)``: the platform's coefficients in a basis of ``L²_m``, then the
``p`` joint positions themselves.  :class:`ManipulatorBasis` lays it out as a
:class:`~endoik.model.bases.Basis` so that every solver, inverse and batch of
endoik runs on it unchanged: each joint is one more input with the single
function ``1/T``, which drives an integrator state ``x_j' = λ_j / T`` from 0 to
``x_j`` at ``T`` exactly (RK4 integrates a constant exactly).

Its metric is the one of the product space::

    ⟨(u₁, x₁), (u₂, x₂)⟩ = ∫ u₁ᵀ R u₂ dt + x₁ᵀ W x₂,

``R = diag(input_weights)`` and ``W = diag(joint_weights)``.  :meth:`gram` is that
metric in coefficient coordinates, which for the joint block is ``W`` itself
(not ``∫ (1/T)² dt``): so the pseudoinverse is the minimal-norm right inverse of
the product space and the solver's steps are its shortest ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..common.arrays import array_module
from ..common.errors import InputError
from ..model.bases import Basis


@dataclass(frozen=True)
class ManipulatorBasis(Basis):
    """The platform's basis, then one coefficient per joint (its position at ``T``).

    Parameters
    ----------
    platform : Basis
        The basis of the platform's controls (Fourier, Legendre, rest-to-rest, segments).
    n_joints : int
        ``p``, the arm's joints.
    input_weights : sequence of float, optional
        ``R``'s diagonal, one positive weight per platform input (default ones).
    joint_weights : sequence of float, optional
        ``W``'s diagonal, one positive weight per joint (default ones).
    """

    platform: Basis = None
    n_joints: int = 0
    input_weights: tuple[float, ...] = ()
    joint_weights: tuple[float, ...] = ()

    def __init__(
        self,
        platform: Basis,
        n_joints: int,
        input_weights: Sequence[float] | None = None,
        joint_weights: Sequence[float] | None = None,
    ):
        if not isinstance(platform, Basis):
            raise InputError("platform", "a Basis of the platform's controls", platform)
        if isinstance(platform, ManipulatorBasis):
            raise InputError("platform", "a basis of the platform's controls alone", platform)
        n_joints = int(n_joints)
        if n_joints < 1:
            raise InputError("n_joints", "at least one joint", n_joints)
        R = _weights(input_weights, platform.n_inputs, "input_weights")
        W = _weights(joint_weights, n_joints, "joint_weights")
        object.__setattr__(self, "platform", platform)
        object.__setattr__(self, "n_joints", n_joints)
        object.__setattr__(self, "input_weights", R)
        object.__setattr__(self, "joint_weights", W)
        object.__setattr__(self, "sizes", tuple(platform.sizes) + (1,) * n_joints)
        object.__setattr__(self, "T", float(platform.T))
        object.__setattr__(self, "metric_is_diagonal", bool(platform.metric_is_diagonal))
        self.__post_init__()

    @property
    def n_platform_inputs(self) -> int:
        return self.platform.n_inputs

    @property
    def platform_size(self) -> int:
        """The number of the platform's coefficients (the joints' come after them)."""
        return self.platform.size

    @property
    def joint_slice(self) -> slice:
        return slice(self.platform.size, self.size)

    def split(self, lam):
        """``(λ_u, x)``: the platform's coefficients and the joint positions."""
        return lam[..., : self.platform.size], lam[..., self.platform.size :]

    def block(self, t, i: int):
        if i < self.platform.n_inputs:
            return self.platform.block(t, i)
        xp = array_module(t)
        t = xp.asarray(t, dtype=xp.float64)
        return xp.ones(t.shape + (1,)) / self.T

    def gram(self) -> np.ndarray:
        """The product metric: ``R_i`` times the platform's block of input ``i``, then ``W``."""
        g = np.asarray(self.platform.gram(), dtype=float)
        out = np.zeros((self.size, self.size))
        for i, s in enumerate(self.platform.sizes):
            o = self.platform.offset(i)
            out[o : o + s, o : o + s] = self.input_weights[i] * g[o : o + s, o : o + s]
        j = self.platform.size
        out[j:, j:] = np.diag(self.joint_weights)
        return out

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.platform.labels) + tuple(f"x{k + 1}" for k in range(self.n_joints))

    def __repr__(self):
        return f"ManipulatorBasis({self.platform!r}, n_joints={self.n_joints})"


def _weights(values, count: int, name: str) -> tuple[float, ...]:
    if values is None:
        return (1.0,) * count
    try:
        w = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(name, f"{count} positive numbers", values) from None
    if w.size == 1:
        w = np.repeat(w, count)
    if w.size != count or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise InputError(name, f"{count} positive finite numbers", values)
    return tuple(float(v) for v in w)
