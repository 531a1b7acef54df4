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


def test_the_documented_counts_are_those_computed(capsys):
    """The iteration counts of ``docs/paper-reproduction.md`` are the ones this run gives."""
    from pathlib import Path

    assert main(["paper", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    ours = {
        r["point"]: str(r["iterations"]) if r["status"] == "converged" else r["status"]
        for r in rows
    }
    page = Path(__file__).resolve().parents[1] / "docs" / "paper-reproduction.md"
    row = next(line for line in page.read_text().splitlines() if line.startswith("| ours |"))
    documented = [cell.strip() for cell in row.strip("|").split("|")[1:]]
    assert documented == [ours[p] for p in POINTS]


def test_the_documented_table_of_runs_is_the_computed_one(capsys):
    """Status, iterations and final error (4 digits) of each point, as documented."""
    from pathlib import Path

    assert main(["paper", "--json"]) == 0
    rows = {r["point"]: r for r in json.loads(capsys.readouterr().out)}
    page = Path(__file__).resolve().parents[1] / "docs" / "paper-reproduction.md"
    lines = page.read_text().splitlines()
    start = lines.index("| point | status | iterations | final error | verified error | paper |")
    for line in lines[start + 2 : start + 2 + len(POINTS)]:
        point, status, iterations, error = (c.strip() for c in line.strip("|").split("|")[:4])
        r = rows[point]
        assert (status, int(iterations)) == (r["status"], r["iterations"]), point
        assert float(error) == pytest.approx(r["error"], rel=6e-4), point
