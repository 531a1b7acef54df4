"""The six built-in scenes: each is planned from its nominal start, and its plan passes a check
written here from the scene file alone: the controls rebuilt from the JSON's basis and
coefficients, integrated again by LSODA with the vehicle's equations written in
``replay.py`` (not the checker's trajectory), shapely geometry, bounds on the samples."""

from __future__ import annotations

import json
import tomllib
from importlib import resources

import numpy as np
import pytest
import shapely
from helpers import run_cli as run
from replay import replay

from endoik.planning import builtin_names

SCENES = (
    "parallel-parking",
    "bay-parking",
    "three-point-turn",
    "slalom",
    "trailer-bay",
    "corridor",
)


def test_the_six_scenes_are_built_in(capsys):
    assert set(SCENES) <= set(builtin_names())
    code, out, _ = run(["scenes", "--json"], capsys)
    assert code == 0
    assert {r["name"] for r in json.loads(out)} >= set(SCENES)


def _obstacles(data):
    """Shapely geometry of each obstacle, from the TOML table directly."""
    out = []
    for o in data.get("obstacles", []):
        if o["type"] == "circle":
            out.append(("circle", shapely.Point(o["center"]), o["radius"]))
        elif o["type"] == "box":
            cx, cy = o["center"]
            L, W = o["size"]
            a = o.get("angle", 0.0)
            rect = shapely.box(-L / 2, -W / 2, L / 2, W / 2)
            import shapely.affinity as aff

            rect = aff.translate(aff.rotate(rect, a, origin=(0, 0), use_radians=True), cx, cy)
            out.append(("polygon", rect, 0.0))
        elif o["type"] == "polygon":
            out.append(("polygon", shapely.Polygon(o["points"]), 0.0))
        else:
            out.append(("halfplane", np.asarray(o["normal"], float), o["offset"]))
    return out


def _bodies(data, q):
    """Footprints at the state q, from the scene's [footprint] (rear-axle reference)."""
    fp = data.get("footprint", {})
    if data["system"] == "unicycle":
        return [("disc", np.array(q[:2]), fp.get("radius", 0.3))]

    def rect(x, y, th, table):
        b, L, W = table["rear_overhang"], table["length"], table["width"]
        local = np.array([[-b, -W / 2], [L - b, -W / 2], [L - b, W / 2], [-b, W / 2]])
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        return ("polygon", np.array([x, y]) + local @ R.T)

    out = [rect(q[0], q[1], q[2], fp)]
    if data["system"] == "car-trailer":
        d = data["parameters"]["hitch_length"]
        th1 = q[4]
        out.append(rect(q[0] - d * np.cos(th1), q[1] - d * np.sin(th1), th1, fp["trailers"][0]))
    return out


def _penetrates(body, obstacle) -> bool:
    kind, geom = body[0], body[1]
    okind = obstacle[0]
    if okind == "halfplane":
        n, c = obstacle[1] / np.linalg.norm(obstacle[1]), obstacle[2] / np.linalg.norm(obstacle[1])
        pts = geom[None] if kind == "disc" else geom
        reach = body[2] if kind == "disc" else 0.0
        return bool(np.min(pts @ n) - reach < c - 1e-9)
    if kind == "disc":
        return shapely.Point(geom).distance(obstacle[1]) < body[2] + obstacle[2] - 1e-9
    poly = shapely.Polygon(geom)
    if okind == "circle":
        return poly.distance(obstacle[1]) < obstacle[2] - 1e-9
    return poly.intersection(obstacle[1]).area > 1e-12


def check_plan_independently(report, data, T=None):
    """Re-integrate the plan of ``report`` and check it against the scene table ``data``."""
    t, q, u = replay(report, data["system"], data.get("parameters", {}))
    if T is not None:
        assert t[-1] == pytest.approx(T)
    goal = np.asarray(data["goal"], dtype=float)
    miss = q[-1] - goal
    miss[2] = (miss[2] + np.pi) % (2 * np.pi) - np.pi
    assert np.linalg.norm(miss) < report["tol"]
    assert np.allclose(q[0], data["start"])

    # Every bound, the scene's and the vehicle's defaults (steering ±0.6, hitch ±1).
    bounds = {k: tuple(v) for k, v in data.get("bounds", {}).items()}
    if data["system"] != "unicycle":
        bounds.setdefault("phi", (-0.6, 0.6))
    if data["system"] == "car-trailer":
        bounds.setdefault("hitch1", (-1.0, 1.0))
    signals = dict(zip(report["input_names"], u.T, strict=True))
    signals.update(zip(report["state_names"], q.T, strict=True))
    if "theta1" in signals:
        signals["hitch1"] = signals["theta"] - signals["theta1"]
    if "phi" in signals:
        signals["rear_speed"] = signals["v"] * np.cos(signals["phi"])
        signals["rear_acceleration"] = np.gradient(signals["rear_speed"], t)
    signals["a"] = np.gradient(signals["v"], t)
    for key, (lo, hi) in bounds.items():
        slack = 1e-3 * (hi - lo) if key in ("a", "rear_acceleration") else 1e-6  # differences
        assert signals[key].min() >= lo - slack, key
        assert signals[key].max() <= hi + slack, key
    if data.get("rest", False):
        assert np.allclose(u[0], 0.0, atol=1e-9) and np.allclose(u[-1], 0.0, atol=1e-9)

    # The footprint never penetrates an obstacle, at every one of the dense samples.
    obstacles = _obstacles(data)
    for k in range(t.size):
        for body in _bodies(data, q[k]):
            for obs in obstacles:
                assert not _penetrates(body, obs), (k, obs)
    return t, q, u


@pytest.mark.parametrize("name", SCENES)
def test_scene_is_planned_and_passes_an_independent_check(name, capsys):
    code, out, err = run(["plan", name, "--json"], capsys)
    report = json.loads(out)
    assert code == 0, (report["status"], report["worst_constraint"])
    assert report["status"] == "converged"
    assert report["max_violation"]["collision"] == 0.0
    data = tomllib.loads(
        (resources.files("endoik.planning") / "scenes" / f"{name}.toml").read_text()
    )
    assert not {"harmonics", "weight", "starts"} & set(data)  # no per-scene knobs
    t, q, u = check_plan_independently(report, data, T=data["T"])

    # The speed's sign changes and the path length, recomputed from the replay.
    v = u[:, 0]
    s = np.sign(v[np.abs(v) > 1e-6])
    assert abs(report["reversals"] - int(np.sum(s[1:] != s[:-1]))) == 0
    length = np.sum(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1))
    assert report["path_length"] == pytest.approx(length, rel=1e-3)
