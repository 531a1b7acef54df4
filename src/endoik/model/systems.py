"""Driftless control systems with outputs, eq. (1): ``q' = G(q) u``, ``y = k(q)``.

A :class:`ControlSystem` is built from plain JAX functions.  Its shapes are
checked once, when it is built, by tracing ``G`` and ``k`` abstractly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from ..common.errors import SystemDefinitionError
from ..common.validate import integer_at_least
from ..common.x64 import enable_x64


def identity_output(q):
    """``k(q) = q``: the output of a system built without one."""
    return q


@dataclass(frozen=True, eq=False)
class ControlSystem:
    """A driftless control system ``q' = G(q) u`` with output ``y = k(q)`` (eq. 1).

    Build one with :meth:`from_functions` (which checks the shapes) or use a
    built-in such as :func:`chained_form`.  Instances are immutable and hash by
    identity, so one object compiles once per problem shape.

    Attributes
    ----------
    vector_fields : callable
        ``G(q) -> (n_states, n_inputs)``; its columns are the vector fields g_i.
    output : callable
        ``k(q) -> (n_outputs,)``.
    n_states, n_inputs, n_outputs : int
        n, m and r of the paper.
    name : str
    state_names, input_names, output_names : tuple of str
    default_lam0 : tuple of float or None
        A sensible initial configuration for the system's default basis.
    default_harmonics : tuple of int or None
        Harmonics per input of the default Fourier basis.
    structure : str or None
        A structure the system declares, checked when it is built:
        ``"chained"`` for the chained form (16) in any dimension, which
        :class:`~endoik.model.exact.Exact` evaluates exactly; ``"power"`` for the power
        form (:func:`power_form`).
    """

    vector_fields: Callable
    output: Callable
    n_states: int
    n_inputs: int
    n_outputs: int
    name: str = "system"
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    default_lam0: tuple[float, ...] | None = None
    default_harmonics: tuple[int, ...] | None = None
    description: str = ""
    extras: dict = field(default_factory=dict)
    structure: str | None = None

    @classmethod
    def from_functions(
        cls,
        G: Callable,
        k: Callable | None = None,
        *,
        n_states: int,
        name: str = "system",
        state_names: Sequence[str] | None = None,
        input_names: Sequence[str] | None = None,
        output_names: Sequence[str] | None = None,
        default_lam0: Sequence[float] | None = None,
        default_harmonics: Sequence[int] | None = None,
        description: str = "",
        extras: dict | None = None,
        structure: str | None = None,
    ) -> ControlSystem:
        """Build a system from ``G(q) -> (n, m)`` and ``k(q) -> (r,)``.

        ``k`` defaults to the identity, ``y = q``.  Both are traced once with
        an abstract ``q`` of shape ``(n_states,)``; a wrong shape raises
        :class:`~endoik.common.errors.SystemDefinitionError`.
        """
        enable_x64()
        n = integer_at_least(n_states, "n_states", 1)
        k = identity_output if k is None else k
        m, r = _input_and_output_sizes(G, k, n)
        if structure is not None:
            _check_structure(G, n, m, structure)
        return cls(
            vector_fields=G,
            n_states=n,
            state_names=_names(state_names, n, "q", "state_names"),
            n_inputs=m,
            input_names=_names(input_names, m, "u", "input_names"),
            output=k,
            n_outputs=r,
            output_names=_names(output_names, r, "y", "output_names"),
            name=name,
            default_lam0=None if default_lam0 is None else tuple(float(v) for v in default_lam0),
            default_harmonics=None if default_harmonics is None else tuple(default_harmonics),
            description=description,
            extras=dict(extras or {}),
            structure=structure,
        )

    def velocity(self, q, u):
        """``G(q) u``, the right-hand side of eq. (1)."""
        return self.vector_fields(q) @ u

    def drift_jacobian(self, q, u):
        """``A = ∂(G(q)u)/∂q`` of eq. (6), by forward-mode autodiff."""
        return jax.jacfwd(lambda x: self.velocity(x, u))(q)

    def output_jacobian(self, q):
        """``C = ∂k/∂q`` of eq. (6)."""
        return jax.jacfwd(self.output)(q)

    def __repr__(self) -> str:
        return (
            f"ControlSystem(name={self.name!r}, n_states={self.n_states}, "
            f"n_inputs={self.n_inputs}, n_outputs={self.n_outputs})"
        )


def _input_and_output_sizes(G, k, n: int) -> tuple[int, int]:
    """``m`` and ``r`` of ``G(q) -> (n, m)`` and ``k(q) -> (r,)``, traced with an abstract ``q``."""
    probe = jax.ShapeDtypeStruct((n,), jnp.float64)
    g_shape = _traced_shape(G, probe, "G")
    if len(g_shape) != 2 or g_shape[0] != n or g_shape[1] < 1:
        raise SystemDefinitionError("G", f"G(q) of shape ({n}, m) with m >= 1", g_shape)
    k_shape = _traced_shape(k, probe, "k")
    if len(k_shape) != 1 or k_shape[0] < 1:
        raise SystemDefinitionError("k", "k(q) of shape (r,) with r >= 1", k_shape)
    return g_shape[1], k_shape[0]


def _traced_shape(fn, probe, argument: str) -> tuple:
    """The shape of ``fn(probe)``; a function that fails to trace is a definition error."""
    try:
        return jax.eval_shape(fn, probe).shape
    except Exception as exc:  # the user's function failed to trace
        raise SystemDefinitionError(
            argument,
            f"a JAX function of q with shape ({probe.shape[0]},) that traces",
            f"error: {exc}",
        ) from None


def _names(names, count, prefix, argument):
    if names is None:
        return tuple(f"{prefix}{i + 1}" for i in range(count))
    names = tuple(str(s) for s in names)
    if len(names) != count:
        raise SystemDefinitionError(argument, f"{count} names", len(names))
    return names


def chained_vector_fields(q):
    """``G(q)`` of the chained form: ``g1 = (1, 0, q2, …, q_{n-1})``, ``g2 = e2``."""
    n = q.shape[0]
    g1 = jnp.concatenate([jnp.ones(1), jnp.zeros(1), q[1 : n - 1]])
    g2 = jnp.zeros(n).at[1].set(1.0)
    return jnp.stack([g1, g2], axis=1)


def power_vector_fields(q):
    """``G(q)`` of the power form: ``g1 = e1``, ``g2 = (0, 1, q1, q1²/2!, …, q1^{n-2}/(n-2)!)``."""
    n = q.shape[0]
    g1 = jnp.zeros(n).at[0].set(1.0)
    tail = [jnp.ones(())]
    for k in range(1, n - 1):
        tail.append(tail[-1] * q[0] / k)
    g2 = jnp.concatenate([jnp.zeros(1), jnp.stack(tail)])
    return jnp.stack([g1, g2], axis=1)


STRUCTURES = {"chained": chained_vector_fields, "power": power_vector_fields}
"""Structures a system may declare, with the vector fields they stand for."""


def _check_structure(G, n, m, structure):
    """A declared structure must hold: ``G`` is compared with it at random states."""
    if structure not in STRUCTURES:
        raise SystemDefinitionError(
            "structure", f"None or one of {', '.join(map(repr, STRUCTURES))}", repr(structure)
        )
    if m != 2 or n < 3:
        raise SystemDefinitionError("structure", f"{structure!r}: 2 inputs and n >= 3", (n, m))
    q = np.random.default_rng(0).standard_normal((3, n))
    got = np.stack([np.asarray(G(jnp.asarray(x))) for x in q])
    want = np.stack([np.asarray(STRUCTURES[structure](jnp.asarray(x))) for x in q])
    if not np.allclose(got, want, rtol=1e-12, atol=1e-12):
        raise SystemDefinitionError(
            "structure", f"G equal to the vector fields of the {structure} form", "a different G"
        )


def chained_form(n_states: int = 4) -> ControlSystem:
    """The chained form with two inputs, eq. (16) for ``n_states = 4``.

    ``q1' = u1``, ``q2' = u2``, ``q_k' = u1 q_{k-1}`` for ``k = 3..n``, and
    ``y = q``.  It is feedback equivalent to a car with ``n_states - 4``
    trailers (the kinematic car for n = 4).  The default basis has the
    harmonics ``h = (1, n − 2)`` and the default configuration is a regular
    one (:func:`_default_chained_lam0`); the paper's ``λ0`` is the paper's
    (:mod:`endoik.paper`).
    """
    n = integer_at_least(n_states, "n_states", 3)
    name = "chained" if n == 4 else f"chained{n}"
    return _nilpotent(chained_vector_fields, n, "chained", name, "chained form (eq. 16 for n = 4)")


def power_form(n_states: int = 4) -> ControlSystem:
    """The power form with two inputs (Murray & Sastry): ``q1' = u1``, ``q2' = u2``,
    ``q_k' = q1^{k-2}/(k-2)! u2`` for ``k = 3..n``, and ``y = q``.

    Like the chained form it is nilpotent and triangular, so
    :class:`~endoik.model.exact.Exact` evaluates its end point exactly.
    """
    n = integer_at_least(n_states, "n_states", 3)
    return _nilpotent(power_vector_fields, n, "power", f"power{n}", "power form")


def _nilpotent(vector_fields, n: int, structure: str, name: str, what: str) -> ControlSystem:
    """A two-input nilpotent form with ``n`` states: the basis ``h = (1, n − 2)`` and the
    regular ``λ0`` of :func:`_default_chained_lam0` by default."""
    harmonics = (1, n - 2)
    return ControlSystem.from_functions(
        vector_fields,
        n_states=n,
        structure=structure,
        name=name,
        default_lam0=tuple(_default_chained_lam0(harmonics)),
        default_harmonics=harmonics,
        description=f"{n}-state {what}",
    )


def _default_chained_lam0(harmonics):
    """A regular configuration: u1 forward with a small ripple, u2 small and mixed."""
    rng = np.random.default_rng(0)
    out = []
    for i, h in enumerate(harmonics):
        block = 0.01 * rng.standard_normal(1 + 2 * h)
        if i == 0:
            block[0] = -5.2
        out.extend(block.tolist())
    return out
