"""The documentation says what the code does: keys, statuses, code blocks, the landing page."""

from __future__ import annotations

import json
import re
import statistics
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
RUN = {"python", "bash", "{.bash .long}", "console", "toml"}
"""Info strings of the code blocks the test suite or ``make docs`` runs (``conftest.py``)."""
NOT_RUN = {"{.bash .skip}", "text", ""}
"""Blocks that are not code (output, formulas) or that make and CI run (``{.bash .skip}``)."""


def _blocks(page: Path):
    """``(info, body)`` of each fenced block (an opening fence, then the next bare one)."""
    blocks, info, body = [], None, []
    for line in page.read_text().splitlines():
        if info is None and line.startswith("```"):
            info, body = line[3:], []
        elif info is not None and line.rstrip() == "```":
            blocks.append((info, "\n".join(body)))
            info = None
        elif info is not None:
            body.append(line)
    assert info is None, f"{page}: a code block is not closed"
    return blocks


def test_every_code_block_is_run_or_marked():
    for page in PAGES:
        for info, body in _blocks(page):
            assert info.strip() in RUN | NOT_RUN, f"{page.relative_to(ROOT)}: ```{info}"
            if info.strip() in ("", "text"):  # a plain block holds no command or program
                assert not re.match(r"\s*(endoik|import|from|python) ", body), (page, body[:80])
                assert not re.search(r"^\$ ", body, re.M), (page, "a session: ```console")


def test_every_scene_key_and_bound_is_documented():
    from endoik.planning.scene import OBSTACLE_KEYS, OPTIONAL, REQUIRED
    from endoik.planning.vehicles import PARAMETERS, make_vehicle

    text = (ROOT / "docs" / "guides" / "scenes.md").read_text()
    obstacle_keys = [k for keys in OBSTACLE_KEYS.values() for k in keys]
    for key in (*REQUIRED, *OPTIONAL, *OBSTACLE_KEYS, *obstacle_keys):
        if key in ("parameters", "footprint", "bounds", "obstacles", "planner"):
            key = f"[{key}]" if key != "obstacles" else "[[obstacles]]"
        assert f"`{key}`" in text or f'"{key}"' in text, key
    for name in PARAMETERS:
        vehicle = make_vehicle(name, {}, {})
        assert f"`{name}`" in text, name
        for bound in vehicle.bound_names:
            assert bound in text, (name, bound)


def test_every_status_is_explained():
    from endoik.solving.status import Status

    text = (ROOT / "docs" / "concepts.md").read_text()
    for status in Status:
        if status.label != "running":  # internal, never returned
            assert f"`{status.label}`" in text, status.label


def test_the_readme_is_a_landing_page():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200
    first_screen = "\n".join(lines[:60])
    assert "own car" in first_screen and "endoik plan" in first_screen


def test_the_perturbed_table_is_made_from_its_results_file():
    results = ROOT / "benchmarks" / "perturbed" / "plan_results.json"
    if not results.exists():
        pytest.skip("no perturbed-start results yet")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from perturbed_report import render
    finally:
        sys.path.pop(0)
    data = json.loads(results.read_text())
    table = render(data)
    for name, scene in data["scenes"].items():
        p = scene["perturbed"]
        assert f"| `{name}` | {p['successes']}/{p['starts']} |" in table
    assert "<!-- results: perturbed -->" in (ROOT / "docs" / "planning.md").read_text()


def test_every_results_table_of_the_site_renders_from_its_file():
    """Each ``<!-- results: NAME -->`` of a page is a table the site's build can make."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    asked = {
        m for page in PAGES for m in re.findall(r"<!-- results: ([\w-]+) -->", page.read_text())
    }
    assert asked <= set(hooks.REPORTS)
    for name in asked:
        table = hooks.on_page_markdown(f"<!-- results: {name} -->", None, None, None)
        assert "\n|" in "\n" + table and "<!--" not in table, name


def test_the_scene_table_shows_each_row_and_its_picture():
    from endoik.apps.gallery import render

    rows = [
        dict(scene="a", status="converged", iterations=3, T=10.0, path_length=8.25,
             reversals=1, min_clearance=0.05, wall_seconds=0.5, picture="a.png"),
        dict(scene="b", status="no_path", iterations=0, T=None, path_length=None,
             reversals=None, min_clearance=None, wall_seconds=0.1, picture="b.png"),
    ]  # fmt: skip
    page = render(rows, "img/")
    assert "| `a` | converged | 3 | 10.0 | 8.2 | 1 | 0.050 | 0.50 |" in page
    assert "| `b` | no_path | 0 | – | – | – | – | 0.10 |" in page
    assert "![a](img/a.png)" in page and "![" not in render(rows, None)


# Measured numbers typed into a page are checked against their results file or a run.


def _agrees(printed: str, value: float) -> bool:
    """``printed`` (``−0.23``, ``5.0e5``, ``26,003``) is ``value`` to its printed precision."""
    text = printed.strip().replace("−", "-").replace(",", "")
    mantissa, _, exponent = text.lower().partition("e")
    unit = 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))
    return abs(float(text) - value) <= 0.5 * unit * (1 + 1e-9)


def _table(text: str, header: str) -> list[list[str]]:
    """The cells of the rows of the Markdown table under ``header``."""
    lines = text.splitlines()
    start = lines.index(header) + 2
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    assert rows, header
    return rows


def _cli_json(*args):
    import contextlib
    import io

    from endoik.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(list(args)) == 0, args
    return json.loads(out.getvalue())


def _peers_report():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import peers_report
    finally:
        sys.path.pop(0)
    return peers_report


def test_the_performance_targets_are_judged_from_the_results_file():
    data = json.loads((ROOT / "benchmarks" / "results.json").read_text())
    report = _peers_report()
    page = (ROOT / "docs" / "benchmarks.md").read_text()
    for name in ("peers", "throughput", "targets", "exact", "exact-targets"):
        assert f"<!-- results: {name} -->" in page, name
    solvers = {s["name"]: s for s in data["solvers"]}
    targets = report.render_targets(data)
    assert f"{solvers[report.SINGLE]['median_ms']:.3f} ms against" in targets
    ratio = solvers[report.IPOPT]["median_ms"] / solvers[report.SINGLE]["median_ms"]
    assert f"RK4: {ratio:.1f}×" in targets
    met = ratio >= report.TARGETS["ratio_to_ipopt"]
    assert ("| yes |" if met else "**no** for a single RK4 solve") in targets.splitlines()[3]
    exact = report.render_exact(data)
    groups = {}
    for row in data["throughput"]:
        if row["threads"] == max(r["threads"] for r in data["throughput"]):
            key = (row["integrator"], row.get("path"), row["states"])
            groups.setdefault(key, []).append(row["solves_per_s"])
    for rates in groups.values():  # the median of the runs of a size, and their span
        assert f"{statistics.median(rates):,.0f} /s" in exact
        if len(rates) > 1:
            assert f"{min(rates):,.0f}–{max(rates):,.0f} in {len(rates)} runs" in exact


def test_the_planning_notes_quote_the_tpcap_results():
    """The two hard TPCAP cases of "What falls short", from `benchmarks/tpcap_results.json`."""
    cases = json.loads((ROOT / "benchmarks" / "tpcap_results.json").read_text())["cases"]
    text = " ".join((ROOT / "docs" / "planning.md").read_text().split())
    gears = re.search(r"finds one with (\d+) changes of gear", text).group(1)
    assert int(gears) == cases["Case7"]["endoik"]["front_end"]["reversals"]
    length = re.search(r"TPCAP case 19 \(a ([\d.]+) m loop", text).group(1)
    assert _agrees(length, cases["Case19"]["endoik"]["path_length"])


@pytest.fixture(scope="module")
def compare_rows():
    rows = _cli_json("compare", "--json", "--no-progress", "--repeats", "1")
    return {(r["method"], r["point"]): r for r in rows}


def test_the_beyond_page_tables_of_iterations_are_those_of_a_run(compare_rows):
    """Sections 2 and 3 of ``docs/beyond.md`` against ``endoik compare --json``."""
    text = (ROOT / "docs" / "beyond.md").read_text()

    def cell(method, point):
        r = compare_rows[method, point]
        if r["status"] == "converged":
            return f"{r['iterations']} / {r['function_evaluations']}"
        return f"{r['status']} ({r['iterations']})"

    header = (
        "| point | extended γ = 0.2 | extended adaptive | pseudo γ = 0.2 | pseudo adaptive "
        "| exchange γ = 0.2 | exchange adaptive |"
    )
    methods = [f"{m}{s}" for m in ("extended", "pseudo", "exchange") for s in ("", "+adaptive")]
    for point, *cells in _table(text, header):
        assert cells == [cell(m, point) for m in methods], point

    names = {"extended": "extended", "exchange": "exchange", "selection": "selection",
             "pseudoinverse": "pseudo", "damped": "damped"}  # fmt: skip
    header = "| method | A | B | C | D | E | F | G | H | solved |"
    for name, *cells, solved in _table(text, header):
        method = names[name.split(" (")[0]]
        ok = []
        for point, printed in zip("ABCDEFGH", cells, strict=True):
            fixed, adaptive = compare_rows[method, point], compare_rows[f"{method}+adaptive", point]
            if fixed["status"] == adaptive["status"] == "converged":
                ok.append(point)
                assert printed == f"{fixed['iterations']} / {adaptive['iterations']}", name
            else:
                assert printed == fixed["status"] == adaptive["status"], (name, point)
        assert solved == ("all" if len(ok) == 8 else "".join(ok)), name


def test_the_beyond_page_solutions_at_c_are_those_of_a_run(compare_rows):
    """The coefficients quoted in Section 3 of ``docs/beyond.md``, against ``endoik compare``."""
    text = " ".join((ROOT / "docs" / "beyond.md").read_text().split())
    num = r"(−?[\d.]+(?:e−?-?\d+)?)"

    def lam(method):
        return compare_rows[method, "C"]["lam"]

    paper = lam("extended")  # λ = (λ10, λ11, λ12, λ20, …, λ24)
    start, end, u1_start, u1_end = re.search(
        rf"λ10 goes from {num} to {num}, and ‖\(λ11, λ12\)‖ from {num} to {num}\.", text
    ).groups()
    from endoik.paper.experiment import PAPER_LAM0

    assert _agrees(start, PAPER_LAM0[0]) and _agrees(end, paper[0])
    assert _agrees(u1_start, float(np.hypot(*PAPER_LAM0[1:3])))
    assert _agrees(u1_end, float(np.hypot(*paper[1:3])))
    assert _agrees(re.search(rf"u2 is driven to {num}", text).group(1), max(map(abs, paper[3:])))

    pseudo = lam("pseudo")
    printed = re.search(r"\*\*Pseudoinverse\.\*\* λ ≈ \(([^)]*)\)", text).group(1).split(", ")
    assert len(printed) == len(pseudo)
    assert all(_agrees(p, v) for p, v in zip(printed, pseudo, strict=True)), printed
    u1, u2, u2_2 = re.search(
        rf"`u1 ≈ {num} cos ωt` and `u2 ≈ {num} cos ωt \+ {num} cos 2ωt`", text
    ).groups()
    assert _agrees(u1, pseudo[2]) and _agrees(u2, pseudo[5]) and _agrees(u2_2, pseudo[7])

    exchange, adaptive = lam("exchange"), lam("exchange+adaptive")
    l11, l12, l24, l24_adaptive = re.search(
        rf"λ11 = {num}, λ12 = {num}, λ24 = {num}, or {num} with the adaptive step", text
    ).groups()
    assert _agrees(l11, exchange[1]) and _agrees(l12, exchange[2])
    assert _agrees(l24, exchange[7]) and _agrees(l24_adaptive, adaptive[7])
    amp, amp_adaptive = re.search(rf"reaches ‖ũ1‖ = {num} \({num} with the adaptive", text).groups()
    assert _agrees(amp, float(np.hypot(*exchange[1:3])))
    assert _agrees(amp_adaptive, float(np.hypot(*adaptive[1:3])))
    selection = re.search(rf"so it needs λ24 = {num}", text).group(1)
    assert _agrees(selection, lam("selection")[7])


def test_the_beyond_page_drift_tables_are_those_of_a_run():
    """Section 1 of ``docs/beyond.md`` against ``endoik track --json``."""
    text = (ROOT / "docs" / "beyond.md").read_text()
    names = {"extended": "extended", "pseudoinverse": "pseudo", "damped": "damped",
             "exchange": "exchange"}  # fmt: skip
    for scheme, header in (
        ("rk4", "| inverse | steps/lap | lap 1 | lap 2 | lap 3 | max tracking error |"),
        ("euler", "| inverse | steps/lap | lap 1 | lap 2 | lap 3 |"),
    ):
        rows = _table(text, header)
        inverses = [names[r[0].split(" (")[0]] for r in rows if r[0]]
        runs = _cli_json(
            "track", "--json", "--no-plots", "--scheme", scheme, "--inverses", ",".join(inverses)
        )
        runs = {r["inverse"]: r for r in runs}
        name = None
        for row in rows:
            name = names[row[0].split(" (")[0]] if row[0] else name
            run = runs[name]
            half = not row[0]
            assert int(row[1]) == run["steps"] * (2 if half else 1), row
            drift = run["drift_half_step" if half else "drift"]
            assert len(drift) == 3 and all(
                _agrees(p, v) for p, v in zip(row[2:5], drift, strict=True)
            ), (scheme, row, drift)
            if scheme == "rk4" and not half:
                assert _agrees(row[5], run["max_tracking_error"]), row


def test_the_exact_map_table_is_that_of_a_run():
    """The paper's experiment with RK4(100) and the exact map, as ``docs/guides/exact.md`` has it
    (the runs of ``tests/test_exact.py::paper_runs``)."""
    import endoik as ek
    from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver

    rk4 = paper_problem()
    exact = rk4.replace(integrator=ek.Exact())
    base = paper_solver()

    def runs(tol, refinements):
        solver = ek.JacobianIK(
            base.inverse, gamma=base.gamma, tol=tol, max_iter=1000, refinements=refinements
        )
        return ek.solve(rk4, solver, PAPER_LAM0), ek.solve(exact, solver, PAPER_LAM0)

    (rk4_6, exact_6), (rk4_12, exact_12) = runs(1e-6, 4), runs(1e-12, 0)

    def count(sol, i):
        status = ek.Status(int(sol.status_code[i])).label
        return (
            str(int(sol.iterations[i]))
            if status == "converged"
            else f"{status} ({int(sol.iterations[i])})"
        )

    header = (
        "| point | RK4(100), tol 1e-6 | exact, tol 1e-6 | RK4(100), tol 1e-12: verified error "
        "| exact, tol 1e-12: iterations, verified error |"
    )
    rows = _table((ROOT / "docs" / "guides" / "exact.md").read_text(), header)
    assert [r[0] for r in rows] == list("ABCDEFGH")
    for i, (point, a, b, c, d) in enumerate(rows):
        assert (a, b) == (count(rk4_6, i), count(exact_6, i)), point
        if exact_12.success[i]:
            assert _agrees(c, float(rk4_12.verified_error[i])), point
            assert exact_12.verified_error[i] < 1e-12
            assert d == f"{count(exact_12, i)}, < 1e-12", point
        else:
            assert (c, d) == ("—", count(exact_12, i)), point
