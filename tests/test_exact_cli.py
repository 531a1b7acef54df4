"""``--integrator exact`` on the commands that solve: solve, paper, compare, track, atlas."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import run_cli as run

import endoik as ek
from endoik.paper.experiment import initial_state


def test_solve_exact_matches_the_library(capsys):
    code, out, _ = run(["solve", "--q0", "10,0,0,0", "--integrator", "exact", "--json"], capsys)
    report = json.loads(out)
    assert code == 0 and report["integrator"] == "exact"
    system = ek.chained_form()  # the command's defaults: the system's and the solver's own
    problem = ek.Problem.create(system, initial_state("A"), integrator=ek.Exact())
    inverse = ek.ClosedFormExtendedInverse(ek.CoefficientScaling.paper(problem.basis, 4))
    sol = ek.solve(problem, ek.JacobianIK(inverse), system.default_lam0)
    assert report["iterations"] == int(sol.iterations)
    np.testing.assert_allclose(report["lam"], sol.lam, rtol=1e-12, atol=1e-14)
    assert report["integration_error"] == 0.0
    assert report["verified_error"] == report["error"] < 1e-6


def test_car_chained_gets_the_exact_map(capsys):
    argv = ["solve", "--system", "car-chained", "--q0", "1,1,0.1,0.1", "--integrator", "exact"]
    code, out, _ = run(argv + ["--json"], capsys)
    report = json.loads(out)
    assert code == 0 and report["integrator"] == "exact"
    assert report["car_error"] < 1e-6


@pytest.mark.parametrize(
    "argv",
    [
        ["solve", "--system", "unicycle", "--q0", "1,0,0"],
        ["paper", "--steps", "100"],
        ["atlas", "--system", "car", "--resolution", "4", "--no-pictures"],
    ],
    ids=lambda a: a[0],
)
def test_a_non_chained_system_or_bad_name_is_one_line(argv, capsys, tmp_path):
    if argv[0] == "paper":  # the paper's system is chained: refuse a bad name instead
        argv = argv + ["--integrator", "euler"]
    else:
        argv = argv + ["--integrator", "exact"]
    if argv[0] == "atlas":
        argv += ["--out", str(tmp_path / "a.zarr")]
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "--integrator" in err and "Traceback" not in err
    if "euler" not in argv:
        assert ("unicycle" in err) or ("car" in err)


def test_paper_exact_has_no_integration_error(capsys):
    code, out, _ = run(["paper", "--integrator", "exact", "--json"], capsys)
    rows = json.loads(out)
    assert code == 0 and len(rows) == 8
    for r in rows:
        assert r["verified_error"] == r["error"]
        assert (r["status"] == "converged") == (r["error"] < 1e-6)


def test_compare_and_track_accept_exact(capsys):
    argv = ["compare", "--integrator", "exact", "--points", "A", "--methods", "extended"]
    code, out, _ = run(argv + ["--repeats", "1", "--no-progress", "--json"], capsys)
    rows = json.loads(out)
    assert code == 0 and rows[0]["status"] == "converged"
    argv = ["track", "--integrator", "exact", "--laps", "1", "--steps", "10", "--no-half-step"]
    code, out, _ = run(argv + ["--inverses", "extended", "--no-plots", "--json"], capsys)
    assert code == 0 and json.loads(out)


def test_atlas_spec_carries_the_integrator():
    from endoik.apps.atlas import make_spec
    from endoik.apps.atlas.build import solver_parts
    from endoik.apps.atlas.spec import AtlasSpec

    spec = make_spec(resolution=3, integrator="exact")
    again = AtlasSpec.from_json(spec.to_json())
    assert again.integrator == "exact"
    assert isinstance(solver_parts(again.to_json(), 0)[2], ek.Exact)
    plain = make_spec(resolution=3)
    assert "integrator" not in json.loads(plain.to_json())  # unchanged for RK4 sweeps
    assert isinstance(solver_parts(plain.to_json(), 0)[2], ek.RK4)
