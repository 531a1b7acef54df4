"""Truncated orthogonal bases of the endogenous configuration space ``L²_m[0, T]``.

A control ``u(t) = P(t) λ`` (eq. 17, truncated) is given by its coefficients
``λ ∈ R^p``.  Each input ``u_i`` has a block of scalar basis functions, the
first of which is the constant ``φ0 = 1``.  The coefficients are ordered input
by input, so for the paper's Fourier basis ``h = (1, 2)``::

    λ = (λ10, λ11, λ12, λ20, λ21, λ22, λ23, λ24)

The bases are orthogonal but not normalised; :meth:`Basis.gram` gives the
L² metric ``M = ∫ P(t)ᵀ P(t) dt`` of eq. (2) in coefficient coordinates.

Rest-to-rest controls (:class:`RestBasis`, functions that vanish at ``t = 0``
and ``t = T``): ``u(0) = u(T) = 0`` is a linear condition ``E λ = 0`` on the coefficients of
any basis (``E`` stacks ``P(0)`` and ``P(T)``).  :class:`RestBasis` wraps a
basis and keeps, input by input, an orthonormal basis ``N_i`` of the null
space of that block of ``E``: its functions are ``φ(t) N_i``.  For the
Fourier basis (27) this is the span of ``sin kωt`` and ``cos kωt − 1``.  The
condition is exact for every coefficient vector, so no penalty is needed.
Its functions are not orthogonal: its metric is block-diagonal, not diagonal.
"""

from __future__ import annotations

import abc
import functools
import math
from dataclasses import dataclass
from typing import ClassVar, final

import jax.numpy as jnp
import numpy as np

from ..common.arrays import array_module
from ..common.errors import InputError
from ..common.validate import as_vector, int_tuple, positive
from ..common.x64 import enable_x64


@dataclass(frozen=True)
class Basis(abc.ABC):
    """Common layout of block bases: ``sizes[i]`` functions for input ``i``.

    A basis gives each input's block of functions (:meth:`block`) and its L² metric
    (:meth:`gram`); the block-diagonal matrix ``P(t)``, the controls and the labels
    follow.  The orthogonal bases derive from :class:`OrthogonalBasis`.
    """

    sizes: tuple[int, ...]
    T: float

    metric_is_diagonal: ClassVar[bool] = True
    """Whether :meth:`gram` is diagonal (orthogonal functions); :mod:`endoik.model.metric`
    takes the full matrix otherwise."""

    def __post_init__(self):
        enable_x64()

    @property
    def n_inputs(self) -> int:
        return len(self.sizes)

    @property
    def size(self) -> int:
        """``p``, the number of coefficients."""
        return sum(self.sizes)

    def offset(self, i: int) -> int:
        """Index of input ``i``'s first coefficient (its constant ``λ_i0``)."""
        return sum(self.sizes[:i])

    def index(self, i: int, k: int) -> int:
        """Index of ``λ_ik`` (input ``i`` counted from 0, function ``k``)."""
        if not 0 <= i < self.n_inputs or not 0 <= k < self.sizes[i]:
            raise InputError("index", f"an input < {self.n_inputs} and a function < sizes[i]")
        return self.offset(i) + k

    @functools.cached_property
    def labels(self) -> tuple[str, ...]:
        """``('λ10', 'λ11', …)`` with inputs counted from 1 as in the paper."""
        return tuple(f"λ{i + 1}{k}" for i, s in enumerate(self.sizes) for k in range(s))

    @abc.abstractmethod
    def block(self, t, i: int):
        """Input ``i``'s functions at time ``t``: shape ``t.shape + (sizes[i],)``, NumPy or
        JAX as ``t`` is (see :meth:`matrix`)."""

    @abc.abstractmethod
    def gram(self) -> np.ndarray:
        """The Gram matrix ``M = ∫_0^T P(t)ᵀ P(t) dt``, the metric of eq. (2)."""

    def matrix(self, t):
        """The basis matrix ``P(t)`` of shape ``t.shape + (m, p)``, block diagonal.

        A NumPy ``t`` gives a NumPy matrix (a constant of a compiled program);
        a JAX array or tracer gives a JAX array.
        """
        xp = array_module(t)
        t = xp.asarray(t, dtype=xp.float64)
        rows = []
        for i, s in enumerate(self.sizes):
            left = xp.zeros(t.shape + (self.offset(i),))
            right = xp.zeros(t.shape + (self.size - self.offset(i) - s,))
            rows.append(xp.concatenate([left, self.block(t, i), right], axis=-1))
        return xp.stack(rows, axis=-2)

    def controls(self, lam, t):
        """``u(t) = P(t) λ``, shape ``t.shape + (m,)``."""
        return jnp.einsum("...mp,p->...m", self.matrix(t), jnp.asarray(lam))

    def check_lam(self, lam, name: str = "lam0"):
        return as_vector(lam, name, self.size, batch=True)


@dataclass(frozen=True)
class OrthogonalBasis(Basis):
    """A basis of orthogonal functions, the same scalar family for every input: its
    metric is diagonal."""

    @abc.abstractmethod
    def functions(self, t, count: int):
        """The first ``count`` scalar functions at time ``t``: shape ``t.shape + (count,)``."""

    @abc.abstractmethod
    def function_norms_squared(self, count: int) -> np.ndarray:
        """``∫ φ_k² dt`` for ``k < count``."""

    def block(self, t, i: int):
        return self.functions(t, self.sizes[i])

    def gram(self) -> np.ndarray:
        """The Gram matrix ``M = ∫_0^T P(t)ᵀ P(t) dt``, the metric of eq. (2): diagonal."""
        return np.diag(np.concatenate([self.function_norms_squared(s) for s in self.sizes]))


@final
@dataclass(frozen=True)
class FourierBasis(OrthogonalBasis):
    """Band-limited Fourier basis of eq. (27).

    Input ``i`` gets ``1, sin ωt, cos ωt, …, sin h_i ωt, cos h_i ωt`` with
    ``ω = 2π/T``: ``1 + 2 h_i`` coefficients.  The paper uses ``h = (1, 2)``.
    """

    harmonics: tuple[int, ...] = (1, 2)

    def __init__(self, harmonics=(1, 2), T: float = 1.0):
        harmonics = int_tuple(harmonics, "harmonics", 0)
        T = positive(T, "T")
        object.__setattr__(self, "harmonics", harmonics)
        object.__setattr__(self, "sizes", tuple(1 + 2 * h for h in harmonics))
        object.__setattr__(self, "T", T)
        self.__post_init__()

    @property
    def omega(self) -> float:
        return 2.0 * math.pi / self.T

    def functions(self, t, count):
        xp = array_module(t)
        t = xp.asarray(t, dtype=xp.float64)
        cols = [xp.ones_like(t)]
        for j in range(1, count):
            harmonic = (j + 1) // 2
            trig = xp.sin if j % 2 == 1 else xp.cos
            cols.append(trig(harmonic * self.omega * t))
        return xp.stack(cols, axis=-1)

    def function_norms_squared(self, count):
        return np.array([self.T] + [self.T / 2.0] * (count - 1))

    def __repr__(self):
        return f"FourierBasis(harmonics={self.harmonics}, T={self.T})"


@final
@dataclass(frozen=True)
class LegendreBasis(OrthogonalBasis):
    """Shifted Legendre polynomials ``P_k(2t/T − 1)``, ``k = 0..d_i`` for input ``i``."""

    degrees: tuple[int, ...] = (2, 4)

    def __init__(self, degrees=(2, 4), T: float = 1.0):
        degrees = int_tuple(degrees, "degrees", 0)
        T = positive(T, "T")
        object.__setattr__(self, "degrees", degrees)
        object.__setattr__(self, "sizes", tuple(d + 1 for d in degrees))
        object.__setattr__(self, "T", T)
        self.__post_init__()

    def functions(self, t, count):
        xp = array_module(t)
        x = 2.0 * xp.asarray(t, dtype=xp.float64) / self.T - 1.0
        cols = [xp.ones_like(x)]
        if count > 1:
            cols.append(x)
        for k in range(1, count - 1):  # Bonnet's recursion
            cols.append(((2 * k + 1) * x * cols[k] - k * cols[k - 1]) / (k + 1))
        return xp.stack(cols[:count], axis=-1)

    def function_norms_squared(self, count):
        return np.array([self.T / (2 * k + 1) for k in range(count)])

    def __repr__(self):
        return f"LegendreBasis(degrees={self.degrees}, T={self.T})"


@final
@dataclass(frozen=True)
class SegmentBasis(OrthogonalBasis):
    """Controls that rest at the joints of consecutive time segments: one block per segment.

    The horizon ``[0, T]`` is cut into segments of the given ``durations``
    (for a car, one per forward or reverse part of a path); on segment ``j``,
    of duration ``Δ_j`` starting at ``t_j``, input ``i`` gets the sines
    ``sin(k π (t − t_j)/Δ_j)``, ``k = 1..h_i``, and vanishes elsewhere.  Every
    control is continuous and zero at every joint and at both ends: the car
    stops at each change of gear and the plan is rest to rest.  The functions
    are orthogonal with ``∫ φ² = Δ_j/2``, so the metric is diagonal.

    Time scaling is exact segment by segment: the controls ``α u(α (t − t_j))``
    on a segment shortened to ``Δ_j/α`` drive the same path (a driftless
    system), so a plan's coefficients on segment ``j`` times ``α_j``, on the
    basis with durations ``Δ_j/α_j``, is the same manoeuvre, faster or slower.

    Coefficients are ordered input by input, and within an input segment by
    segment: ``λ_i = (segment 0: k = 1..h_i, segment 1: …)``.
    """

    durations: tuple[float, ...] = (1.0,)
    harmonics: tuple[int, ...] = (3, 3)

    def __init__(self, durations, harmonics=(3, 3)):
        d = tuple(positive(float(x), "durations") for x in durations)
        if not d:
            from ..common.errors import InputError

            raise InputError("durations", "at least one segment")
        harmonics = int_tuple(harmonics, "harmonics", 1)
        object.__setattr__(self, "durations", d)
        object.__setattr__(self, "harmonics", harmonics)
        object.__setattr__(self, "sizes", tuple(len(d) * h for h in harmonics))
        object.__setattr__(self, "T", float(sum(d)))
        self.__post_init__()

    @property
    def edges(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    @property
    def breakpoints(self) -> np.ndarray:
        """The joints, where the controls' derivatives jump (the checker integrates between)."""
        return self.edges[1:-1]

    def functions(self, t, count):
        xp = array_module(t)
        t = xp.asarray(t, dtype=xp.float64)
        h = count // len(self.durations)
        cols = []
        for a, d in zip(self.edges[:-1], self.durations, strict=True):
            tau = (t - a) / d
            inside = (tau >= 0.0) & (tau <= 1.0)
            for k in range(1, h + 1):
                cols.append(xp.where(inside, xp.sin(k * math.pi * xp.clip(tau, 0.0, 1.0)), 0.0))
        return xp.stack(cols, axis=-1)

    def function_norms_squared(self, count):
        h = count // len(self.durations)
        return np.repeat(np.asarray(self.durations) / 2.0, h)

    def controls_at(self, t: float, lam) -> np.ndarray:
        """``u(t) = P(t) λ`` at one instant (NumPy), from the one segment that holds ``t``."""
        edges = self.edges
        j = int(np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(self.durations) - 1))
        tau = min(max((float(t) - edges[j]) / self.durations[j], 0.0), 1.0)
        out = np.empty(self.n_inputs)
        for i, h in enumerate(self.harmonics):
            c = np.asarray(lam)[self.segment_index(i, j)]
            out[i] = np.sin(math.pi * tau * np.arange(1, h + 1)) @ c
        return out

    def segment_index(self, i: int, j: int) -> slice:
        """The coefficients of input ``i`` on segment ``j``."""
        h = self.harmonics[i]
        o = self.offset(i) + j * h
        return slice(o, o + h)

    def scaled(self, factors):
        """The basis with segment ``j`` shortened ``factors[j]`` times (see the class notes)."""
        f = np.asarray(factors, dtype=float)
        return SegmentBasis(tuple(np.asarray(self.durations) / f), self.harmonics)

    def scale_coefficients(self, lam, factors):
        """``λ`` of the same manoeuvre on :meth:`scaled` ``(factors)``."""
        lam = np.array(lam, dtype=float)
        for i in range(self.n_inputs):
            for j, a in enumerate(np.asarray(factors, dtype=float)):
                lam[self.segment_index(i, j)] *= a
        return lam

    def __repr__(self):
        d = ", ".join(f"{x:.4g}" for x in self.durations)
        return f"SegmentBasis(durations=({d}), harmonics={self.harmonics})"


@final
class RestBasis(Basis):
    """The functions of ``base`` that vanish at both ends of ``[0, T]``.

    Its functions are not orthogonal: its metric (:meth:`gram`) is block-diagonal,
    not diagonal.

    Parameters
    ----------
    base : Basis
        For instance ``FourierBasis((3, 4), T)``.
    """

    metric_is_diagonal = False

    def __init__(self, base: OrthogonalBasis):
        if not isinstance(base, OrthogonalBasis):
            raise InputError("base", "an orthogonal basis (FourierBasis, LegendreBasis, ...)", base)
        blocks = []
        sizes = []
        for s in base.sizes:
            ends = base.functions(np.array([0.0, base.T]), s)  # (2, s)
            _, sv, vt = np.linalg.svd(ends)
            rank = int(np.sum(sv > 1e-10 * max(sv.max(), 1.0)))
            null = vt[rank:].T  # (s, s - rank)
            blocks.append(null)
            sizes.append(null.shape[1])
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "null_spaces", tuple(blocks))
        object.__setattr__(self, "sizes", tuple(sizes))
        object.__setattr__(self, "T", base.T)
        self.__post_init__()

    def __setattr__(self, name, value):
        raise AttributeError("RestBasis is immutable")

    def __hash__(self):
        return hash((RestBasis, self.base))

    def __eq__(self, other):
        return isinstance(other, RestBasis) and other.base == self.base

    def block(self, t, i: int):
        """The base's functions of input ``i`` times the null space ``N_i``."""
        xp = array_module(t)
        return self.base.functions(t, self.base.sizes[i]) @ xp.asarray(self.null_spaces[i])

    def gram(self) -> np.ndarray:
        """``∫ P(t)ᵀ P(t) dt = Nᵀ M_base N`` block by block (block-diagonal, not diagonal)."""
        g = np.asarray(self.base.gram())
        out = np.zeros((self.size, self.size))
        for i, null in enumerate(self.null_spaces):
            b, o = self.base.offset(i), self.offset(i)
            block = g[b : b + null.shape[0], b : b + null.shape[0]]
            out[o : o + null.shape[1], o : o + null.shape[1]] = null.T @ block @ null
        return out

    def __repr__(self):
        return f"RestBasis({self.base!r})"
