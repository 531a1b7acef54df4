"""Smoke test of the peer benchmark harness (benchmarks/peers; CasADi is the ``peers`` extra).

Each peer solves the paper's point A of the common discrete problem, and its
answer, re-integrated by an adaptive integrator independent of every solver,
reaches the target to below 1e-6.  No timings are checked here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from peers import CommonProblem, all_peers, reintegrated_error  # noqa: E402
from peers.common import initial_state  # noqa: E402


@pytest.fixture(scope="module")
def common():
    return CommonProblem()


def test_common_problem_is_endoiks_discrete_map(common):
    """The peers' RK4 map, written independently, is endoik's RK4(100) map."""
    import jax.numpy as jnp

    from endoik.model.kinematics import endpoint
    from endoik.paper.experiment import paper_problem

    problem = paper_problem("B")
    problem = problem.replace(q0=jnp.asarray(problem.q0[0]), target=jnp.asarray(problem.target[0]))
    lam = common.lam0 + np.linspace(-0.3, 0.4, 8)
    ours = np.asarray(endpoint(problem, jnp.asarray(lam)))
    np.testing.assert_allclose(common.endpoint(initial_state("B"), lam), ours, atol=1e-12)


def test_reintegration_sees_a_wrong_answer(common):
    """The check is not vacuous: λ0 itself is far from reaching the target from A."""
    assert reintegrated_error(initial_state("A"), common.lam0) > 1.0


@pytest.mark.parametrize(
    "index", range(4), ids=["ipopt", "sqpmethod", "sqpmethod-qrqp", "least-squares"]
)
def test_each_peer_solves_point_a(common, index):
    peer = all_peers(common)[index]
    result = peer.solve(initial_state("A"))
    assert result.success, peer.name
    assert result.error < common.tol
    # The discrete problem is solved ...
    assert np.linalg.norm(common.endpoint(initial_state("A"), result.lam)) < common.tol
    # ... and the answer holds up under an independent, high-accuracy integrator.
    assert reintegrated_error(initial_state("A"), result.lam) < 1e-6


def test_the_planning_peers_zero_order_hold_is_a_basis():
    """CasADi's controls in the planning benchmark (``plan_peers.PiecewiseConstant``): its
    Gram matrix is ``∫ Pᵀ P dt``, by the midpoint rule on a grid that splits every
    interval (exact for a zero-order hold)."""
    from plan_peers import PiecewiseConstant

    b = PiecewiseConstant(2, 5, 2.0)
    t = (np.arange(1000) + 0.5) * (2.0 / 1000)
    P = np.asarray(b.matrix(t))  # (N, inputs, p)
    gram = np.einsum("nip,niq->pq", P, P) * (2.0 / 1000)
    assert np.allclose(b.gram(), gram)
    assert np.allclose(b.breakpoints, [0.4, 0.8, 1.2, 1.6])
