"""The paper's reproduction: ``endoik reproduce --out DIR``.

:func:`reproduce` computes everything once (:mod:`.compute`), checks the
paper's claims (:mod:`.claims`), draws its figures (:mod:`.figures`) and
writes ``results.json``, ``claims.json`` (one object per claim: its verdict and
the predicate that decided it) and ``report.md`` (:mod:`.report`).  The
iteration-count investigation is in :mod:`.study` (readings of the text) and
:mod:`.iteration` (the jitted loop that runs them).
"""

from __future__ import annotations

import time
from pathlib import Path

from ...common.jsonio import dumps
from ...common.x64 import enable_x64

FILES = (
    "fig1.png",
    "fig2.png",
    "fig3.png",
    "fig4.png",
    "fig5.png",
    "fig6.png",
    "fig7.png",
    "figC.png",
    "figG.png",
    "fig8.png",
    "fig9.png",
    "results.json",
    "claims.json",
    "report.md",
)
"""What a run writes (for the paper's points A–H)."""


def reproduce(out, *, steps: int = 100, run_study: bool = True, progress=None) -> dict:
    """Reproduce the paper into the folder ``out``; return the content of ``results.json``.

    Parameters
    ----------
    out : path
        Created if missing; existing files of the same names are replaced.
    steps : int
        RK4 steps on [0, T].
    run_study : bool
        Run the iteration-count study, the repeatability loop and the points
        near C and G.
    progress : callable, optional
        ``progress(stage, start=bool)``, called around each stage.
    """
    from ...common.validate import integer_at_least
    from .claims import check_all, to_json
    from .compute import compute
    from .figures import draw_all
    from .report import report_markdown, results_json

    enable_x64()
    integer_at_least(steps, "steps", 4)
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(steps, run_study=run_study, progress=progress)

    def stage(name, fn):
        if progress is not None:
            progress(name, start=True)
        t = time.perf_counter()
        value = fn()
        r.timings[name] = time.perf_counter() - t
        if progress is not None:
            progress(name, start=False)
        return value

    claims = stage("checking claims", lambda: check_all(r))
    files = stage("drawing figures", lambda: draw_all(r, out))
    files = [*files, "results.json", "claims.json", "report.md"]
    data = results_json(r, claims, files)
    (out / "results.json").write_text(dumps(data))
    (out / "claims.json").write_text(dumps(to_json(claims)))
    elapsed = time.perf_counter() - t0
    (out / "report.md").write_text(report_markdown(r, claims, files, elapsed))
    data["elapsed_s"] = elapsed
    return data


def _stages() -> tuple[str, ...]:
    from . import compute

    return (*compute.STAGES, "checking claims", "drawing figures")


STAGES = _stages()
"""The stages :func:`reproduce` reports to its ``progress`` callback, in order."""
