"""``endoik paper``: the table and the JSON interface of the eight-point experiment."""

from __future__ import annotations

import json

import pytest

from endoik.cli import main
from endoik.paper.experiment import POINTS


def test_paper_json(capsys):
    assert main(["paper", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["point"] for r in rows] == list(POINTS)
    for r in rows:
        assert {"point", "angle_deg", "status", "iterations", "error", "lam"} <= set(r)
        assert len(r["lam"]) == 8
        assert r["angle_deg"] == 45.0 * POINTS.index(r["point"])
    status = {r["point"]: r["status"] for r in rows}
    assert all(status[p] == "converged" for p in "ABDEFH")
    assert status["C"] != "converged" and status["G"] != "converged"


def test_paper_table(capsys):
    assert main(["paper"]) == 0
    out = capsys.readouterr().out
    for point in POINTS:
        assert f" {point} " in out
    assert "paper" in out


def test_paper_rejects_bad_settings(capsys):
    with pytest.raises(SystemExit) as info:
        main(["paper", "--gamma", "0"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--gamma" in err[0]
