"""Where on a line should the chained-form robot go so that its plan costs least?

The plan to a target ``y(s) = a + s·b`` is ``λ*(s)``, the solution of the
extended Jacobian inverse (the point of the leaf ``H(λ) = H(λ0)`` with
``K(λ) = y(s)``).  Its control energy is ``‖u‖²_{L²} = λ*ᵀ M λ*`` (``M`` the Gram
matrix of the basis, eq. 2).  ``jax.grad`` differentiates it through the
implicit function theorem (``dλ*/dy = J#``), without differentiating the
iterations, so a few Newton steps on ``s`` find the cheapest point of the line.

Run:  python examples/cheapest_target_on_a_line.py
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

import endoik as ek
from endoik.paper.experiment import PAPER_LAM0, paper_solver


def main() -> None:
    basis = ek.FourierBasis((1, 2))
    problem = ek.Problem.create(ek.chained_form(), q0=[10.0, 0.0, 0.0, 0.0], basis=basis)
    solver = paper_solver(gamma=1.0)  # the paper's extended inverse, Newton-length steps
    gram = jnp.asarray(np.diag(basis.gram()))
    a, b = jnp.array([0.0, 0.0, 0.0, 0.0]), jnp.array([0.0, 1.0, 0.0, 0.5])

    @jax.jit
    def energy(s):
        lam = ek.solve(problem.replace(target=a + s * b), solver, PAPER_LAM0).lam
        return jnp.sum(gram * lam * lam)

    slope, curvature = jax.jit(jax.grad(energy)), jax.jit(jax.grad(jax.grad(energy)))
    s = 0.0
    for step in range(8):
        g, h = float(slope(s)), float(curvature(s))
        print(f"step {step}: s = {s:+.6f}   energy = {float(energy(s)):.6f}   dE/ds = {g:+.3e}")
        if abs(g) < 1e-10:
            break
        s -= g / h
    # Check the minimum against the energy of re-solves on either side.
    h = 1e-3
    assert float(energy(s)) <= min(float(energy(s - h)), float(energy(s + h)))
    print(f"cheapest target: {np.round(np.asarray(a + s * b), 6)} (energy {float(energy(s)):.6f})")


if __name__ == "__main__":
    main()
