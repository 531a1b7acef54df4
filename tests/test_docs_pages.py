"""The documentation says what the code does: keys, statuses, code blocks, the landing page."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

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
    from endoik.apps.planning.scene import OBSTACLE_KEYS, OPTIONAL, REQUIRED
    from endoik.apps.planning.vehicles import PARAMETERS, make_vehicle

    text = (ROOT / "docs" / "guides" / "scenes.md").read_text()
    obstacle_keys = [k for keys in OBSTACLE_KEYS.values() for k in keys]
    for key in (*REQUIRED, *OPTIONAL, *OBSTACLE_KEYS, *obstacle_keys):
        if key in ("parameters", "footprint", "bounds", "obstacles"):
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
    from endoik.apps.planning.gallery import render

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
