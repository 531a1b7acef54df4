"""Build-time content of the documentation site (an MkDocs hook).

* ``scenes.md``: the built-in scenes planned by the current planner while the
  site is built, its table and pictures made from the files the planning wrote
  (:mod:`endoik.apps.gallery`), so no number on that page is typed.
* The benchmark pictures of ``benchmarks/`` under ``benchmarks/`` in the site.
* ``<!-- results: NAME -->`` in a page: the table of a results file
  (:data:`REPORTS`), rendered while the site is built.
* ``<!-- imports: PACKAGE -->`` in a page: the import graph of a subpackage, read
  from the source by the layers test's own reader (``tests/test_layers.py``).
"""

from __future__ import annotations

import importlib
import json
import re
import sys
import tempfile
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]

REPORTS = {
    "perturbed": ("benchmarks/perturbed/plan_results.json", "perturbed_report"),
    "startup": ("benchmarks/startup_results.json", "startup_report"),
    "startup-cache": ("benchmarks/startup_results.json", "startup_report:render_cache"),
    "peers": ("benchmarks/results.json", "peers_report"),
    "throughput": ("benchmarks/results.json", "peers_report:render_throughput"),
    "targets": ("benchmarks/results.json", "peers_report:render_targets"),
    "exact": ("benchmarks/results.json", "peers_report:render_exact"),
    "exact-targets": ("benchmarks/results.json", "peers_report:render_exact_targets"),
    "local-planner": ("benchmarks/local_planner_results.json", "local_planner_report"),
    "atlas-4096": ("benchmarks/atlas_results.json", "atlas_report"),
    "scale": ("benchmarks/scale_results.json", "scale_report"),
    "driving": ("benchmarks/driving_results.json", "driving_report"),
    "parking": ("benchmarks/driving_results.json", "driving_report:render_parking"),
    "mm": ("benchmarks/mm_results.json", "mm_report"),
    "mm-comparison": ("benchmarks/mm_results.json", "mm_report:render_comparison"),
}
"""Tables a page may ask for: the results file and the function of ``benchmarks/`` that
renders it (``module``, for its ``render``, or ``module:function``)."""

HEADER = """# The built-in scenes, planned

This page is made while the documentation is built: each built-in scene
(`endoik scenes`) is planned by the current planner with its defaults, and the
table and pictures below are made from the files that planning wrote
(`python -m endoik.apps.gallery DIR` writes the same files; `make demo`
writes them into `results/plans/`). Times are of one plan, compilation included,
on the machine that built this page.

"""


def on_files(files, config):
    from endoik.apps.gallery import plan_builtins, read_rows, render

    for png in sorted((ROOT / "benchmarks").glob("*.png")):
        files.append(
            File(
                f"benchmarks/{png.name}",
                src_dir=str(ROOT),
                dest_dir=config.site_dir,
                use_directory_urls=config.use_directory_urls,
            )
        )
    out = Path(tempfile.mkdtemp(prefix="endoik-docs-scenes-"))
    plan_builtins(out)
    rows = read_rows(out)
    files.append(File.generated(config, "scenes.md", content=HEADER + render(rows, "img/scenes/")))
    for row in rows:
        files.append(
            File.generated(
                config, f"img/scenes/{row['picture']}", abs_src_path=str(out / row["picture"])
            )
        )
    return files


def _table(match) -> str:
    name = match.group(1)
    if name not in REPORTS:
        raise ValueError(f"<!-- results: {name} -->: no such results table ({', '.join(REPORTS)})")
    path, target = REPORTS[name]
    module, _, function = target.partition(":")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        render = getattr(importlib.import_module(module), function or "render")
    finally:
        sys.path.pop(0)
    return render(json.loads((ROOT / path).read_text()))


def _imports(match) -> str:
    package = match.group(1)
    sys.path.insert(0, str(ROOT / "tests"))
    try:
        from test_layers import imports, layer, modules
    finally:
        sys.path.pop(0)
    known = modules()
    inside = sorted(m for m in known if m.startswith(package + "."))
    if not inside:
        raise ValueError(f"<!-- imports: {package} -->: no modules")
    rows = ["| module | imports in the package | imports below it |", "|---|---|---|"]
    for mod in inside:
        found = imports(mod, known[mod], known)
        own = sorted(t.removeprefix(package + ".") for t in found if t.startswith(package + "."))
        below = sorted(
            {".".join(t.split(".")[:2]) for t in found if not t.startswith(package + ".")}
            - {package},
            key=layer,
        )
        name = mod.removeprefix(package + ".")
        rows.append(
            f"| `{name}` | {', '.join(f'`{t}`' for t in own) or '–'} | "
            f"{', '.join(f'`{t}`' for t in below) or '–'} |"
        )
    return "\n".join(rows)


def on_page_markdown(markdown, page, config, files):
    markdown = re.sub(r"<!-- imports: ([\w.]+) -->", _imports, markdown)
    return re.sub(r"<!-- results: ([\w-]+) -->", _table, markdown)
