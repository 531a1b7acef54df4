"""``endoik reproduce``: every file, the results.json interface, and its numbers re-checked."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import chained_endpoint

from endoik.cli import main
from endoik.paper.experiment import PAPER_RADIUS, PAPER_T, POINTS
from endoik.paper.reproduce import FILES
from endoik.paper.reproduce.claims import FAILS, HOLDS, UNCHECKABLE
from endoik.paper.reproduce.predicates import OPS
from endoik.paper.singularities import det_e_formula


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    assert main(["reproduce", "--out", str(out), "--steps", "50"]) == 0
    return out, json.loads((out / "results.json").read_text())


def test_every_file_is_written(run):
    out, data = run
    for name in FILES:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert sorted(data["files"]) == sorted(FILES)
    for name in FILES:
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_results_json_points(run):
    """results.json's rows, recomputed from their own λ by an independent integration.

    Only ``results.json`` is read: the start from the paper's formula
    ``q0 = (r cos a, 0, 0, r sin a)``, ``a = 45°·k``, the end point of the reported λ
    integrated by SciPy.  The reported error (``--steps 50`` RK4, or its refinement) and
    the verified error must agree with it within the reported integration error; a
    converged row reaches the target of the continuous system within ``tol``.
    """
    _, data = run
    assert [p["point"] for p in data["points"]] == list(POINTS)
    tol = data["settings"]["tol"]
    for k, p in enumerate(data["points"]):
        for key in (
            "point",
            "angle_deg",
            "status",
            "iterations",
            "error",
            "verified_error",
            "paper_iterations",
            "paper_error",
        ):
            assert key in p
        a = np.pi / 4.0 * k
        q0 = [PAPER_RADIUS * np.cos(a), 0.0, 0.0, PAPER_RADIUS * np.sin(a)]
        np.testing.assert_allclose(p["q0"], q0, rtol=0, atol=1e-12)
        assert p["angle_deg"] == pytest.approx(np.degrees(a))
        exact_error = np.linalg.norm(chained_endpoint(q0, np.asarray(p["lam"]), PAPER_T))
        slack = p["integration_error"] + 1e-12
        assert abs(p["verified_error"] - exact_error) <= slack, p["point"]
        assert abs(p["error"] - exact_error) <= 2.0 * slack, p["point"]
        if p["status"] == "converged":
            assert p["error"] < tol and exact_error < tol, p["point"]
        else:
            assert exact_error > 1.0, p["point"]


def test_results_json_singularities_are_zeros_of_det_E(run):
    _, data = run
    roots = np.array(data["singularities"]["lambda10"])
    assert roots.size >= 1
    for r in roots:
        d = max(1e-7 * abs(r), 1e-15)
        left, right = det_e_formula([r - d, r + d])
        assert left * right < 0
    np.testing.assert_allclose(
        data["singularities"]["lambda10_numerical"], roots, rtol=1e-5, atol=1e-12
    )


def test_claims_have_verdicts(run):
    _, data = run
    assert len(data["claims"]) >= 20
    for c in data["claims"]:
        assert c["verdict"] in (HOLDS, FAILS, UNCHECKABLE)
        assert c["computed"] and c["reason"] and c["claim"] and c["predicate"]
    text = " ".join(c["source"] for c in data["claims"])
    for eq in ("(14)", "(15)", "(29)", "(30)", "(31)"):
        assert eq in text


def test_claims_json_verdicts_are_their_comparisons(run):
    """claims.json, study included: every numeric verdict is ``measured op threshold``."""
    out, data = run
    claims = json.loads((out / "claims.json").read_text())
    assert claims == data["claims"]
    for c in claims:
        if "op" in c:
            holds = OPS[c["op"]](c["measured"], c["threshold"])
            assert c["verdict"] == (HOLDS if holds else FAILS), c["claim"]
        else:
            assert c["verdict"] == UNCHECKABLE or isinstance(c["measured"], list | dict)


def test_report_prints_each_test_beside_its_verdict(run):
    out, data = run
    text = (out / "report.md").read_text()
    for c in data["claims"]:
        assert c["predicate"].replace("|", "\\|") in text


def test_study_baseline_equals_the_library_solver(run):
    """The study's own loop (its own integrator and counting) against endoik.solve.

    The study iterates on one discrete kinematics; the library refines its
    integration where the refined check fails (at 50 steps B, D, F and H do),
    so the counts are compared where it did not.
    """
    _, data = run
    readings = {r["name"]: r for r in data["iteration_study"]["readings"]}
    compared = 0
    for p in data["points"]:
        ours = readings["euler"]["points"][p["point"]]
        assert ours["status"] == p["status"]
        if p["status"] == "converged" and p["refinements"] == 0:
            assert ours["iterations"] == p["iterations"]
            compared += 1
    assert compared >= 2


def test_report_sections(run):
    out, data = run
    text = (out / "report.md").read_text()
    for heading in (
        "## Results",
        "## Symbolic derivation",
        "## Algorithmic singularities",
        "## Why our iteration counts differ",
        "## Claims checked",
    ):
        assert heading in text
    for p in data["points"]:
        assert f"| {p['point']} |" in text


def test_bad_steps_is_one_line_and_exit_2(capsys, tmp_path):
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--out", str(tmp_path), "--steps", "1"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--steps" in err[0]
