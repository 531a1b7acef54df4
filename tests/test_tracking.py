"""Path tracking: repeatability of the extended inverse on closed paths, drift of the others."""

from __future__ import annotations

import json

import numpy as np
import pytest

import endoik as ek
from endoik.apps.tracking import CirclePath, PathTracker, l2_distance, start_on_path, track
from endoik.cli import main
from endoik.model.kinematics import endpoint
from endoik.paper.experiment import PAPER_LAM0, initial_state, paper_inverse
from endoik.robots import registry


@pytest.fixture(scope="module")
def setting(basis):
    # The command line's cached system: `endoik track` below reuses what is compiled here.
    system = registry.get_system("chained")
    problem = ek.Problem.create(system, initial_state("A"), basis=basis, integrator=ek.RK4(50))
    path = CirclePath.create((0.0, 0.0, 0.0, 5.0), 5.0)
    lam_start = start_on_path(problem, path, PAPER_LAM0)
    return problem, path, lam_start


@pytest.fixture(scope="module")
def laps(setting):
    """One lap for each inverse, scheme and step count used below."""
    problem, path, lam_start = setting
    out = {}
    for name, inverse in (("extended", paper_inverse()), ("pseudo", ek.Pseudoinverse())):
        for scheme, steps in (("rk4", 40), ("rk4", 80), ("euler", 100), ("euler", 200)):
            tracker = PathTracker(inverse, steps=steps, scheme=scheme, gamma=10.0)
            out[name, scheme, steps] = track(problem, path, tracker, lam_start, laps=1)
    return out


def test_circle_is_closed_and_passes_through_the_paper_target():
    path = CirclePath.create((0.0, 0.0, 0.0, 5.0), 5.0)
    np.testing.assert_allclose(path(1.0), path(0.0), atol=1e-12)
    np.testing.assert_allclose(path(0.75), 0.0, atol=1e-12)
    assert np.isclose(np.linalg.norm(np.asarray(path(0.3)) - np.array([0, 0, 0, 5.0])), 5.0)


def test_start_is_on_the_path(setting):
    problem, path, lam_start = setting
    np.testing.assert_allclose(endpoint(problem, lam_start), path(0.0), atol=1e-9)


def test_extended_inverse_tracks_the_path_and_conserves_h(setting, laps):
    problem, path, _ = setting
    tr = laps["extended", "rk4", 80]
    assert tr.success
    # K(λ(s)) follows y_d(s) along the whole lap, recomputed here independently.
    for k in (0, 20, 40, 60, 80):
        np.testing.assert_allclose(endpoint(problem, tr.lam[k]), path(tr.s[k]), atol=1e-4)
    # H is a first integral of the flow (annihilation property 15).
    h = tr.augmenting
    assert np.max(np.abs(h - h[0])) < 1e-8 * np.max(np.abs(h[0]))
    # The configuration moves far from the start in between.
    assert np.max(l2_distance(problem.basis, tr.lam, tr.lam[0])) > 1.0


def test_repeatability_tolerance_shrinks_with_the_step(laps):
    coarse = laps["extended", "rk4", 40].drift[0]
    fine = laps["extended", "rk4", 80].drift[0]
    assert fine < 1e-4
    assert fine < coarse / 8  # fourth order: halving the step divides the drift by ~16
    coarse = laps["extended", "euler", 100].drift[0]
    fine = laps["extended", "euler", 200].drift[0]
    assert 0.35 < fine / coarse < 0.65  # first order


def test_pseudoinverse_does_not_return(laps):
    """The pseudoinverse has no first integral: its drift is the same at every step size."""
    coarse = laps["pseudo", "rk4", 40].drift[0]
    fine = laps["pseudo", "rk4", 80].drift[0]
    assert fine > 0.1
    assert abs(fine / coarse - 1.0) < 0.01
    assert laps["pseudo", "euler", 200].drift[0] > 0.1
    # ... although it tracks the path just as well as the extended inverse.
    assert laps["pseudo", "rk4", 80].max_error < 1e-4


def test_drift_accumulates_over_laps_for_the_pseudoinverse(setting):
    problem, path, lam_start = setting
    ext = track(problem, path, PathTracker(paper_inverse(), steps=40), lam_start, laps=3)
    pse = track(problem, path, PathTracker(ek.Pseudoinverse(), steps=40), lam_start, laps=3)
    assert np.all(np.diff(pse.drift) > 0.1)
    assert np.max(ext.drift) < 1e-3
    np.testing.assert_allclose(ext.lap_ends[-1], lam_start, atol=1e-3)


@pytest.mark.parametrize(
    "make",
    [
        lambda: CirclePath.create((0.0, 0.0, 0.0, 0.0), -1.0),
        lambda: CirclePath.create((0.0, 0.0, 0.0, 0.0), 1.0, axes=(0, 0)),
        lambda: PathTracker(paper_inverse(), scheme="midpoint"),
        lambda: PathTracker(paper_inverse(), steps=0),
    ],
)
def test_bad_settings_are_input_errors(make):
    with pytest.raises(ek.InputError):
        make()


def test_batched_problem_is_rejected(chained, basis):
    problem = ek.Problem.create(chained, np.zeros((2, 4)), basis=basis)
    path = CirclePath.create((0.0, 0.0, 0.0, 0.0), 1.0)
    with pytest.raises(ek.InputError, match="problem"):
        track(problem, path, PathTracker(paper_inverse()), PAPER_LAM0)


def test_track_json_and_plots(tmp_path, capsys):
    argv = ["track", "--json", "--laps", "2", "--steps", "40", "--no-half-step"]
    argv += ["--inverses", "extended,pseudo", "--rk4-steps", "50", "--out", str(tmp_path)]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["inverse"] for r in rows] == ["extended", "pseudo"]
    for r in rows:
        assert len(r["drift"]) == 2 and all(d >= 0 for d in r["drift"])
    ext, pse = rows
    assert max(ext["drift"]) < 1e-3 < min(pse["drift"])
    for name in ("track_drift.png", "track_paths.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_track_table(capsys):
    argv = ["track", "--laps", "1", "--steps", "40", "--inverses", "extended", "--no-plots"]
    assert main(argv + ["--rk4-steps", "50", "--no-half-step", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "extended" in out and "lap 1" in out


@pytest.mark.parametrize(
    "args, name",
    [
        (["--scheme", "leapfrog"], "--scheme"),
        (["--inverses", "magic"], "--inverses"),
        (["--point", "Z"], "--point"),
        (["--radius", "0"], "radius"),
    ],
)
def test_track_rejects_bad_input(capsys, args, name):
    with pytest.raises(SystemExit) as info:
        main(["track", "--no-plots", *args])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]
