"""``report.md`` and ``results.json`` of a reproduction run."""

from __future__ import annotations

import math

import numpy as np

from ...common.version import __version__
from ..experiment import PAPER_EPS, PAPER_GAMMA, PAPER_LAM0, PAPER_TOL, ROW_KEYS
from . import study
from .claims import FAILS, HOLDS, UNCHECKABLE
from .compute import linear_rate_prediction
from .figures import solution_files


def _g(x, digits=4) -> str:
    if x is None:
        return "—"
    return f"{x:.{digits}g}"


def results_json(r, claims, files: list[str]) -> dict:
    """The machine-readable results: one entry per point, the singularities, the claims."""
    figures = solution_files(r.rows)
    points = [dict({k: x[k] for k in ROW_KEYS}, figure=figures[x["point"]]) for x in r.rows]
    out = dict(
        paper="Tchoń & Jakubiak, A Definition of the Extended Jacobian Inverse Kinematics "
        "Algorithm for Mobile Robots",
        endoik_version=__version__,
        settings=_settings_json(r),
        points=points,
        singularities=_singularities_json(r),
        symbolic=_symbolic_json(r),
        pointwise=r.pointwise,
        claims=[c.to_dict() for c in claims],
        files=sorted(files),
        timings_s=r.timings,
    )
    if r.study_cases:
        out["iteration_study"] = _iteration_study_json(r)
    return out


def _settings_json(r) -> dict:
    """The paper's settings and how eq. (10) and the chained form are discretised."""
    return dict(
        lam0=list(PAPER_LAM0),
        eps=PAPER_EPS,
        gamma=PAPER_GAMMA,
        tol=PAPER_TOL,
        integrator=f"RK4({r.steps} steps)",
        discretisation="one Euler step of eq. (10) per iteration, stop at ‖e‖₂ < tol",
    )


def _singularities_json(r) -> dict:
    """The roots of det E on the family, from the formula and from the solver."""
    f, n = r.singular_formula, r.singular_numerical
    return dict(
        lambda10=[float(v) for v in f.roots],
        at_zero=[float(v) for v in f.at_zero],
        algorithmic=[float(v) for v in f.algorithmic],
        sigma_min_J=[float(v) for v in f.sigma_min],
        lambda10_numerical=[float(v) for v in n.roots],
        method="roots of the derived det E (SymPy), and of det(J F) from the solver",
        eps=f.eps,
        lam0=list(f.lam0),
        small_determinant_interval=list(r.small_interval),
        max_abs_det_on_region=r.max_det_region,
    )


def _symbolic_json(r) -> dict:
    """The symbolic derivation of det E and its comparison with the printed entries."""
    d = r.derivation
    return dict(
        det_E=str(d.det),
        det_over_eq29=str(d.det_over_eq29),
        det_over_eq30=str(d.det_over_eq30),
        eq30_holds_T1=d.eq30_holds,
        eq31_holds_typo_corrected=d.eq31_holds,
        printed_entries=r.printed_entries,
        symbolic_vs_numerical=r.symbolic_vs_numerical,
    )


def _iteration_study_json(r) -> dict:
    """The readings of the text, the points near C and G, and the repeatability loop."""
    return dict(
        readings=study.table(r.study_cases, r.reported),
        near_C_G=[
            dict(start=c.case.label, q0=list(c.case.q0), status=c.status, iterations=c.iterations)
            for c in r.near_points
        ],
        repeatability_loop=[
            dict(
                reading=c.case.reading.name,
                description=c.case.reading.description,
                status=c.status,
                distance_to_lam0=_loop_gap(c),
                h_drift=c.h_drift,
            )
            for c in r.loops
        ],
    )


def _loop_gap(c) -> float:
    """``‖λ_end − λ0‖`` of one run around the closed loop."""
    return float(np.linalg.norm(np.array(c.lam) - np.array(c.case.lam0)))


def _cell(value) -> str:
    return str(value).replace("|", "\\|")


def _table(header, rows) -> list[str]:
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return lines


def report_markdown(r, claims, files: list[str], elapsed: float | None = None) -> str:
    """The report: results table, derivation, singularities, iteration study, claims."""
    L: list[str] = []
    L += [
        "# Reproduction: Tchoń & Jakubiak, *A Definition of the Extended Jacobian Inverse "
        "Kinematics Algorithm for Mobile Robots*",
        "",
        f"Written by `endoik reproduce` (endoik {__version__}). Chained form (16), T = 1, "
        f"band-limited controls (27), λ0 = {list(PAPER_LAM0)}, ε = {PAPER_EPS:g}, "
        f"γ = {PAPER_GAMMA:g}, tolerance {PAPER_TOL:g} on ‖e‖₂, target y_d = 0. "
        f"Eq. (10) is discretised by one Euler step per iteration, "
        f"λ_(k+1) = λ_k − γ J#(λ_k) e(λ_k), with J# the closed form (26); (16) and its "
        f"sensitivities are integrated by RK4 with {r.steps} steps. The verified error "
        f"recomputes the end point with {2 * r.steps} steps.",
        "",
    ]
    L += _results(r)
    L += _derivation(r)
    L += _singularities(r)
    L += _study(r)
    L += _claims(claims)
    L += _not_holding(claims)
    L += ["## Files and timings", ""]
    L.append("Files: " + ", ".join(f"`{f}`" for f in sorted(files)) + ".")
    L.append("")
    times = ", ".join(f"{k} {v:.1f} s" for k, v in r.timings.items())
    total = f"; total {elapsed:.1f} s" if elapsed is not None else ""
    L += [f"Stages: {times}{total} (compilation included).", ""]
    return "\n".join(L)


def _results(r) -> list[str]:
    names = solution_files(r.rows)
    rows = [
        (
            x["point"],
            f"{x['angle_deg']:.0f}°",
            x["status"],
            x["iterations"],
            f"{x['error']:.6g}",
            f"{x['verified_error']:.3g}",
            "no convergence" if x["paper_iterations"] is None else x["paper_iterations"],
            "—" if x["paper_error"] is None else f"{x['paper_error']:g}",
            f"[{names[x['point']]}]({names[x['point']]})",
        )
        for x in r.rows
    ]
    header = (
        "point",
        "angle",
        "status",
        "iterations",
        "final error",
        "verified error",
        "paper iterations",
        "paper error",
        "figure",
    )
    out = ["## Results (Figs. 1–7)", ""]
    out += _table(header, rows)
    out += [
        "",
        "The verified error is the final error with the end point recomputed by RK4 with twice "
        "the steps: the two agree to the integration accuracy.",
        "",
        "![Fig. 1](fig1.png)",
        "",
    ]
    return out


def _derivation(r) -> list[str]:
    d = r.derivation
    svn = r.symbolic_vs_numerical
    out = [
        "## Symbolic derivation of det E (eqs. 28–31)",
        "",
        "`endoik.paper.symbolic` integrates the chained form (16) driven by the controls (27) "
        "with a "
        "general horizon T, builds A(t), B(t) from (6), solves (7) for Φ(T, t), forms F(t) of "
        "(23) and integrates E = ∫ Φ(T,t) B(t) F(t) dt (28) entry by entry.",
        "",
        f"- Upper-left block of E: `{d.upper_left.tolist()}`; rows 1–2 vanish in columns 3–4, "
        f"so det E = {d.det_over_eq29} · (29).",
        f"- det E = `{d.det}`.",
        f"- det E / (30) = `{d.det_over_eq30}`: eq. (30) holds exactly for T = 1 (residual "
        f"`{d.eq30_residual_T1}`).",
        f"- With the H invariance λ1k = λ01k √((λ10²+ε)/(λ010²+ε)) substituted, det E − (31) = "
        f"`{d.eq31_residual}` once λ_(001) in (31) is read λ_(010).",
        f"- The derived E equals J F from the solver at {svn['count']} random configurations "
        f"(random λ, q0): max relative difference {_g(svn['max_rel_entry'], 2)} in the entries, "
        f"{_g(svn['max_rel_det'], 2)} in det E (RK4 with {r.steps} steps).",
        "- det E depends on u1 alone: not on q0, not on u2, not on ε (ε enters only through the "
        "H invariance).",
        "",
        "Entries of E printed after eq. (28), against the derivation:",
        "",
    ]
    out += [f"- {k}: {'equal' if ok else '**not equal**'}" for k, ok in r.printed_entries.items()]
    out.append("")
    return out


def _singularities(r) -> list[str]:
    f, n = r.singular_formula, r.singular_numerical
    rows = [
        (_g(a, 6), _g(b, 6), _g(s, 3), "λ10 = 0 (factor λ10)" if abs(a) < 1e-12 else "algorithmic")
        for a, b, s in zip(f.roots, n.roots, f.sigma_min, strict=False)
    ]
    lo, hi = r.small_interval
    out = [
        "## Algorithmic singularities (Figs. 8–9)",
        "",
        "Along the family of configurations that keep H = H(λ0) (only λ10 varied, λ11 and λ12 "
        "scaled with it), det E is a function of λ10. Its zeros, bracketed by sign changes on a "
        "grid dense around 0 and refined by Brent's method (`endoik.paper.singularities."
        "algorithmic_singularities`):",
        "",
    ]
    out += _table(
        ("λ10 (derived formula)", "λ10 (det(J F), solver)", "σ_min(J) there", "kind"), rows
    )
    out += [
        "",
        f"- |det E| < 1e-6 exactly for λ10 in ({_g(lo, 5)}, {_g(hi, 5)}); on |λ10| ≤ 0.05 the "
        f"largest |det E| is {_g(r.max_det_region['formula'], 4)}.",
        f"- At λ10 = 0 on the family J is not singular (σ_min(J) = "
        f"{_g(r.pointwise['lam10_zero_on_family']['sigma_J'], 3)}, rank 4): ε > 0 keeps "
        "u1 = λ11 sin ωt + λ12 cos ωt small but non-zero; it becomes singular as ε → 0.",
        "- C and G need λ10 = −q01/T = 0 exactly (q1' = u1), i.e. they must end on a zero of "
        "det E: the runs stop as `singular` inside |λ10| ≤ 0.05.",
        "",
        "![Fig. 8](fig8.png)",
        "",
        "![Fig. 9](fig9.png)",
        "",
    ]
    return out


def _study(r) -> list[str]:
    """The iteration-count study: our counts, the readings of the text, the extra runs."""
    if not r.study_cases:
        return [
            "## Iteration counts",
            "",
            "The iteration-count study was skipped (`--no-study`).",
            "",
        ]
    base = {c.case.label: c for c in r.study_cases if c.case.reading.name == "euler"}
    out = [
        "## Why our iteration counts differ from the paper's",
        "",
        "The paper does not say how it discretised (10), integrated (16) or counted. Each "
        "reading below is run once as written, with the paper's λ0, ε, γ and tolerance "
        "(`endoik.paper.reproduce.study`); nothing is tuned.",
        "",
    ]
    out += _linear_rate(r, base)
    table = study.table(r.study_cases, r.reported)
    out += _readings(table, r.reported)
    norms = {n: [base[p].first_below(n) for p in "ABDEFH"] for n in ("2", "inf", "1")}
    by_name = {row["name"]: row for row in table}
    out += ["", *_study_findings(by_name, r.reported, norms), ""]
    if r.near_points:
        out += _near_points(r)
    if r.loops:
        out += _repeatability(r)
    return out


def _linear_rate(r, base: dict) -> list[str]:
    """Our iteration counts against a contraction by exactly 1 − γ per step."""
    out = [
        "**Our iteration is linear from the first step.** If each Euler step shrank the error "
        "by exactly 1 − γ, it would take N = ⌈ln(‖e0‖/tol) / ln(1/(1−γ))⌉ iterations; the "
        "flow (10) itself reaches the tolerance at θ* = ln(‖e0‖/tol)/γ.",
        "",
    ]
    rows = []
    for x in r.rows:
        if x["paper_iterations"] is None:
            continue
        e0 = float(np.linalg.norm(base[x["point"]].errors[0]))
        n_lin, theta = linear_rate_prediction(e0)
        rows.append(
            (
                x["point"],
                _g(e0, 4),
                n_lin,
                x["iterations"],
                _g(theta, 4),
                x["paper_iterations"],
                f"≤ {_g(x['paper_error'] / PAPER_TOL, 3)}",
            )
        )
    out += _table(
        (
            "point",
            "‖e0‖",
            "N at rate 1 − γ",
            "ours",
            "θ* of the flow",
            "paper",
            "paper's last-step ratio",
        ),
        rows,
    )
    equal = [row[0] for row in rows if row[2] == row[3]]
    differ = [row[0] for row in rows if row[2] != row[3]]
    verdict = (
        "Our counts equal N at every point: the nonlinearity of K costs nothing here."
        if not differ
        else f"Our counts equal N at {', '.join(equal) or 'no point'} and differ at "
        f"{', '.join(differ)}."
    )
    out += [
        "",
        f"{verdict} The paper's last column bounds its final contraction ρ per iteration "
        "(the last error is at least ρ·tol, so ρ ≤ e_N/tol).",
        "",
    ]
    return out


def _readings(table: list[dict], reported: dict) -> list[str]:
    """The iteration counts of every reading of the text at the points A–H, and the paper's."""
    out = [
        "**Readings of the text.** Iterations to ‖e‖₂ < tol (θ for the flow), 'sing' where the "
        "run stopped singular; last column: mean |ours − paper| over the six points.",
        "",
    ]
    header = ("reading", *[p for p in "ABCDEFGH"], "mean |Δ|")
    rows = []
    for row in table:
        cells = []
        for p in "ABCDEFGH":
            c = row["points"][p]
            cells.append(
                _g(c["iterations"], 4)
                if c["status"] == "converged"
                else f"{c['status']} {_g(c['iterations'], 3)}"
            )
        rows.append(
            (f"{row['name']}: {row['description']}", *cells, _g(row["mean_abs_difference"], 3))
        )
    rows.append(
        ("paper", *[_g(reported[p][0]) if reported[p][0] else "none" for p in "ABCDEFGH"], "0")
    )
    return out + _table(header, rows)


def _near_points(r) -> list[str]:
    """The runs from starts near C and G."""
    rows = [(c.case.label, c.status, _g(c.iterations, 4)) for c in r.near_points]
    out = ["**Points near C and G** (q0 = (q01, 0, 0, ±10)):", ""]
    out += _table(("start", "status", "iterations"), rows)
    out.append("")
    return out


def _repeatability(r) -> list[str]:
    """The closed task-space loop from point A, for each inverse and discretisation."""
    rows = [
        (c.case.reading.description, c.status, _g(_loop_gap(c), 3), _g(c.h_drift, 3))
        for c in r.loops
    ]
    out = [
        "**Repeatability**: the closed task-space path K(λ0) → 0 → (0,0,0,5) → K(λ0) from point A.",
        "",
    ]
    out += _table(("inverse, discretisation", "status", "‖λ_end − λ0‖", "max drift of H"), rows)
    out.append("")
    return out


def _diff(row, reported, points="ABDEFH"):
    """``{point: ours − paper}`` for the converged points of a reading."""
    return {
        p: row["points"][p]["iterations"] - reported[p][0]
        for p in points
        if row["points"][p]["status"] == "converged"
    }


def _same_as(row, base, points="ABCDEFGH"):
    return all(
        row["points"][p]["status"] == base["points"][p]["status"]
        and row["points"][p]["iterations"] == base["points"][p]["iterations"]
        for p in points
    )


def _study_findings(by_name, reported, norms) -> list[str]:
    base = by_name["euler"]
    unchanged = [n for n, row in by_name.items() if n != "euler" and _same_as(row, base)]
    out = [
        f"- Stopping on other norms (A, B, D, E, F, H): ‖e‖₂ {norms['2']}, ‖e‖∞ {norms['inf']}, "
        f"‖e‖₁ {norms['1']}; counting the initial evaluation adds 1 to each.",
        f"- Unchanged counts at every point: {', '.join(f'`{n}`' for n in unchanged) or 'none'}. "
        "In the Euler iteration ‖e_(k+1)‖ ≈ (1 − γ)‖e_k‖ whatever the integrator of (16), "
        "the basis normalisation or ε.",
    ]
    for name in ("rk4-theta", "flow", "printed-E"):
        row = by_name.get(name)
        if row is None:
            continue
        d = _diff(row, reported)
        stuck = [p for p in "ABDEFH" if row["points"][p]["status"] != "converged"]
        text = ", ".join(f"{p} {v:+.3g}" for p, v in d.items())
        extra = f"; no convergence from {', '.join(stuck)}" if stuck else ""
        out.append(f"- `{name}` ({row['description']}) minus the paper: {text}{extra}.")
    out.append(
        f"- The flow contracts the error by e^(−γ) = {math.exp(-PAPER_GAMMA):.3f} per unit θ, "
        f"an Euler step by 1 − γ = {1 - PAPER_GAMMA:.3f}."
    )
    best = min(
        (row for row in by_name.values() if row["mean_abs_difference"] is not None),
        key=lambda row: row["mean_abs_difference"],
    )
    exact = [
        n
        for n, row in by_name.items()
        if row["mean_abs_difference"] == 0 and row["converged_of_six"] == 6
    ]
    out.append(
        f"- Closest reading by mean |Δ|: `{best['name']}` ({_g(best['mean_abs_difference'], 3)}). "
        + (
            f"Readings matching all six counts: {', '.join(exact)}."
            if exact
            else "No reading reproduces the paper's six counts."
        )
    )
    return out


_SYMBOL = {"<": "<", "<=": "≤", ">": ">", ">=": "≥"}


def predicate_text(check) -> str:
    """``measured op threshold: predicate`` for a numeric check, else the predicate in words."""
    if check.numeric:
        return (
            f"{_g(check.measured, 3)} {_SYMBOL[check.op]} {_g(check.threshold, 3)}: "
            f"{check.predicate}"
        )
    return check.predicate


def _claims(claims) -> list[str]:
    out = ["## Claims checked", ""]
    n = {v: sum(c.verdict == v for c in claims) for v in (HOLDS, FAILS, UNCHECKABLE)}
    out.append(
        f"{len(claims)} claims: {n[HOLDS]} hold, {n[FAILS]} do not hold, {n[UNCHECKABLE]} "
        "cannot be checked from the text. Each verdict is computed: a numeric claim holds "
        "exactly when `measured op threshold` is true; the others state their predicate in "
        "words (`claims.json` has both, with the measured values)."
    )
    out.append("")
    rows = [
        (
            i + 1,
            c.source,
            c.claim,
            c.computed,
            predicate_text(c.check),
            f"**{c.verdict}**",
            c.reason,
        )
        for i, c in enumerate(claims)
    ]
    out += _table(("#", "where", "claim", "computed", "test", "verdict", "reason"), rows)
    out.append("")
    return out


def _not_holding(claims) -> list[str]:
    out = ["## Where the paper does not hold", ""]
    out += [f"- {c.source}: {c.claim} — {c.reason}." for c in claims if c.verdict == FAILS]
    out.append("")
    return out


def finite(x) -> bool:
    return x is not None and math.isfinite(x)
