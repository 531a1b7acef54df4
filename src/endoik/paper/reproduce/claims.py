"""The paper's claims, each checked against what was computed.

Every claim gets a verdict — ``holds``, ``does not hold`` or ``cannot be
checked`` — computed by a predicate of :mod:`.predicates` from the measured
values, and a one-line reason.  The values the paper prints (its singular
values, its bound on ``det E``, its count of singularities) are read from
``paper_claims.json`` and its table from ``paper_reported.json``; they are
compared with, never used in, the computation.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib.resources import files

import numpy as np

from ..experiment import PAPER_GAMMA, PAPER_TOL
from . import predicates as pred
from .predicates import FAILS, HOLDS, UNCHECKABLE, Verdict

__all__ = ["FAILS", "HOLDS", "UNCHECKABLE", "Claim", "check_all", "printed_values", "to_json"]


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, what was computed, and the predicate that decided it."""

    source: str
    claim: str
    computed: str
    reason: str
    check: Verdict

    @property
    def verdict(self) -> str:
        return self.check.verdict

    def to_dict(self) -> dict:
        """One entry of ``claims.json``: ``measured op threshold`` or a predicate in words."""
        c = self.check
        out = dict(source=self.source, claim=self.claim, verdict=c.verdict, reason=self.reason)
        out["predicate"] = c.predicate
        out["measured"] = c.measured
        if c.numeric:
            out["op"] = c.op
            out["threshold"] = c.threshold
        out["computed"] = self.computed
        return out


def printed_values() -> dict:
    """The numbers the paper states in Section VI (``paper_claims.json``)."""
    text = files("endoik.paper.reproduce").joinpath("paper_claims.json").read_text()
    return json.loads(text)


def _g(x, digits=4) -> str:
    return f"{x:.{digits}g}"


def check_all(r) -> list[Claim]:
    """Every claim, in the order of the paper."""
    out: list[Claim] = []
    for part in (_derivation, _singularities, _experiment, _properties, _iterations):
        out.extend(part(r))
    return out


def _j_bound(x: dict) -> float:
    """The error of J at one λ: ``2·(16/15)‖J_N − J_2N‖₂ + 16u‖J‖₂`` (integration, rank tol)."""
    k = pred.RICHARDSON_MARGIN * pred.RICHARDSON_RK4
    return k * x["dJ"] + 16 * pred.UNIT_ROUNDOFF * x["norm_J"]


def _det_bound(x: dict) -> float:
    """The error of det E at one λ, from ``‖ΔE‖₂ ≤ 2·(16/15)‖E_N − E_2N‖₂ + c·8·u‖J‖‖F‖``."""
    k = pred.RICHARDSON_MARGIN * pred.RICHARDSON_RK4
    delta = k * x["dE"] + pred.roundoff_bound(8, x["norm_J"] * x["norm_F"])
    return pred.determinant_error_bound(delta, x["norm_E"], 4)


def _derivation(r) -> list[Claim]:
    d = r.derivation
    printed = {k: ok for k, ok in r.printed_entries.items() if "(corrected)" not in k}
    corrected = [k for k, ok in r.printed_entries.items() if "(corrected)" in k and ok]
    wrong = [k for k, ok in printed.items() if not ok]
    svn = r.symbolic_vs_numerical
    exact = r.checks["symbolic_residuals"]
    return [
        Claim(
            "Sec. VI, E after eq. (28)",
            "The entries of E printed after eq. (28)",
            f"{len(printed) - len(wrong)} of the {len(printed)} legible printed entries equal "
            f"the derived ones; not equal: {'; '.join(wrong) or 'none'}",
            "entry (3,1) repeats entry (4,1); the derived (3,1) is ∫(φ0 + λ10ũ1/(λ10²+ε)) q2 dt "
            f"({'checked' if corrected else 'not confirmed'}; it does not enter det E)",
            pred.printed_entries(printed),
        ),
        Claim(
            "eq. (29)",
            "Rows 1–2 of E are (1,0,0,0), (0,1,0,0), so "
            "det E = <φ1,Φ32><φ2,Φ42> − <φ1,Φ42><φ2,Φ32>",
            f"derived upper-left block {d.upper_left.tolist()}, rows 1–2 vanish in columns 3–4; "
            f"det E / (29) = {d.det_over_eq29}",
            "holds for T = 1, which the paper's ∫φ0 dt = 1 assumes; for general T a factor T² "
            "appears",
            pred.exact_identity(exact["eq29"], "rows 1–2 of E − (I₂ 0)| + |det E − (29), at T = 1"),
        ),
        Claim(
            "eq. (30)",
            "det E = λ10/(64π³) (8λ10² + λ12² − 6λ10λ12 − λ11²)",
            f"SymPy: det E = {d.det}; det E − (30) at T = 1: {d.eq30_residual_T1}; symbolic E vs "
            f"J F at {svn['count']} random configurations: max relative difference "
            f"{_g(svn['max_rel_entry'], 2)} (entries), {_g(svn['max_rel_det'], 2)} (det)",
            f"exact for T = 1 (sign and factors agree); for general T, det E = "
            f"{d.det_over_eq30} · (30)",
            pred.exact_identity(exact["eq30"], "det E − (30), at T = 1"),
        ),
        Claim(
            "eq. (31)",
            "det E along the H-invariant family (with λ_{001} in the prefactor)",
            f"(30) with λ11, λ12 = λ011, λ012 · √((λ10²+ε)/(λ010²+ε)) minus (31): "
            f"{d.eq31_residual}",
            "equal once the index typo λ_{001} is read λ_{010} (and 'λ010, λ011 and λ011' as "
            "λ010, λ011, λ012); as printed λ_{001} is undefined",
            pred.exact_identity(exact["eq31"], "det E on the family − (31) typo corrected, T = 1"),
        ),
    ]


def _match(printed: str, roots: np.ndarray) -> float:
    """The computed root of the printed value's sign nearest to it (NaN if none)."""
    value = float(printed)
    same = roots[np.sign(roots) == np.sign(value)]
    if same.size == 0:
        return float("nan")
    return float(same[np.argmin(np.abs(same - value))])


def _singularities(r) -> list[Claim]:
    """Sec. VI: the algorithmic singularities on the H-invariant family."""
    p = printed_values()
    algorithmic = r.singular_formula.algorithmic
    return [
        _singularity_count(r, p),
        *[_printed_root(text, algorithmic) for text in p["algorithmic_singularities_printed"]],
        _original_singularity(r),
        _small_determinant(r, p),
    ]


def _singularity_count(r, p: dict) -> Claim:
    """The number of algorithmic singularities besides λ10 = 0."""
    f, n = r.singular_formula, r.singular_numerical
    roots = r.checks["roots"]
    algorithmic = f.algorithmic
    return Claim(
        "Sec. VI",
        f"Besides λ10 = 0 there are {p['algorithmic_singularity_count']} algorithmic "
        "singularities (roots of det E on the family)",
        f"roots of the derived det E: {[_g(v, 5) for v in f.roots]}; of det(J F) from the "
        f"solver: {[_g(v, 5) for v in n.roots]}",
        f"{algorithmic.size} sign changes besides λ10 = 0 on a grid dense around 0 "
        f"(|λ10| up to {_g(10 * max(abs(f.lam0[0]), 1), 3)})",
        pred.singularity_count(
            algorithmic,
            roots["sign_change"],
            f.roots,
            n.roots,
            roots["numerical_error"],
            p["algorithmic_singularity_count"],
        ),
    )


def _printed_root(text: str, algorithmic: np.ndarray) -> Claim:
    """One algorithmic singularity the paper prints, against the computed root of its sign."""
    root = _match(text, algorithmic)
    check = pred.printed_root(root, text)
    return Claim(
        "Sec. VI",
        f"An algorithmic singularity at λ10 = {text}",
        f"computed root of that sign {_g(root, 5)} (formula), relative difference "
        f"{_g(abs(root - float(text)) / abs(root), 2)}",
        "agrees to the printed digits"
        if check.verdict == HOLDS
        else f"the printed value is {_g(abs(root / float(text)), 3)}× too small in "
        f"magnitude; the root is {_g(root / 1e-5, 3)}e-05",
        check,
    )


def _original_singularity(r) -> Claim:
    """λ10 = 0 on the family as a singularity of the kinematics."""
    zero = r.pointwise["lam10_zero_on_family"]
    lam0 = r.pointwise["lam0"]
    check = pred.kinematic_singularity(zero["sigma_J"], _j_bound(zero))
    return Claim(
        "Sec. VI",
        "λ10 = 0 is 'the original singular configuration' (a singularity of the kinematics)",
        f"at λ10 = 0 on the family: det E = {_g(zero['det_E'], 2)}, rank J = "
        f"{int(zero['rank_J'])}, σ_min(J) = {_g(zero['sigma_J'], 3)}, its error bound "
        f"{_g(_j_bound(zero), 2)} (at λ0: σ_min(J) = {_g(lam0['sigma_J'], 3)})",
        "with ε > 0 the family keeps u1 = λ11 sin ωt + λ12 cos ωt ≠ 0 at λ10 = 0, so J is "
        "surjective (nearly singular); it is a zero of det E from the factor λ10, singular "
        "only as ε → 0"
        if check.verdict != HOLDS
        else "σ_min(J) is within the error of J",
        check,
    )


def _small_determinant(r, p: dict) -> Claim:
    """The paper's bound on |det E| near λ10 = 0."""
    threshold, region = p["small_determinant_threshold"], p["small_determinant_region"]
    lo, hi = r.small_interval
    worst = max(r.max_det_region.values())
    return Claim(
        "Sec. VI",
        f"|det E| < {threshold:g} for |λ10| ≤ {region:g} on the family",
        f"max |det E| on |λ10| ≤ {region:g}: {_g(r.max_det_region['formula'], 4)} (formula), "
        f"{_g(r.max_det_region['numerical'], 4)} (det(J F)); |det E| < {threshold:g} "
        f"exactly on ({_g(lo, 4)}, {_g(hi, 4)})",
        f"the bound is reached at |λ10| ≈ {_g(min(-lo, hi), 3)}"
        + (f", just outside {region:g}" if min(-lo, hi) > region else f", inside {region:g}"),
        pred.small_determinant(worst, threshold),
    )


def _row(r, point):
    return next(x for x in r.rows if x["point"] == point)


def _experiment(r) -> list[Claim]:
    """Secs. V, VII and Figs. 1–9: the runs from the paper's points A–H."""
    failing = [x for x in r.rows if x["paper_iterations"] is None]
    statuses = {x["point"]: x["status"] for x in failing}
    converged = [x for x in r.rows if x["status"] == "converged"]
    out = [_no_convergence(failing, statuses), _start_needs_lam10_zero(r, statuses)]
    if r.near_points:
        out.append(_near_points(r))
    out += _iteration_counts(r)
    out += [_final_errors(r, converged), _smoothness(converged), _figures()]
    return out


def _no_convergence(failing: list[dict], statuses: dict) -> Claim:
    """No convergence from the points the paper lists as failing (C and G)."""
    detail = "; ".join(
        f"{x['point']}: {x['status']} after {x['iterations']} iterations, λ10 = "
        f"{_g(x['lam'][0], 3)}, det E = {_g(float(x['solution'].measure), 3)}, "
        f"error {_g(x['error'], 3)}"
        for x in failing
    )
    return Claim(
        "Sec. V",
        f"No convergence from {' and '.join(statuses)}",
        detail,
        "both runs stop when E becomes numerically singular (rcond < 1e-13)"
        if all(s == "singular" for s in statuses.values())
        else "statuses: " + ", ".join(f"{k} {v}" for k, v in statuses.items()),
        pred.no_convergence(statuses),
    )


def _start_needs_lam10_zero(r, statuses: dict) -> Claim:
    """From the failing points every solution has λ10 = −q01/T = 0."""
    from .. import experiment as paper

    starts = {p: _row(r, p)["q0"] for p in statuses}
    q01 = max(abs(q[0]) for q in starts.values())
    bound = paper.PAPER_RADIUS * pred.UNIT_ROUNDOFF * (2 + 6 * math.pi)
    return Claim(
        "Sec. V",
        f"From {' and '.join(statuses)} the solution requires λ10 = 0",
        "q1' = u1 gives q1(T) = q01 + λ10 T exactly, so every solution has λ10 = −q01/T; "
        + ", ".join(f"q01 = {_g(q[0], 2)} ({p})" for p, q in starts.items()),
        "and λ10 = 0 is a zero of det E on the family the algorithm is confined to",
        pred.start_coordinate_zero(q01, bound),
    )


def _near_points(r) -> Claim:
    """Runs from starts near C and G."""
    ok = [c.case.label for c in r.near_points if c.status == "converged"]
    bad = [c for c in r.near_points if c.status != "converged"]
    failing_q01 = sorted({c.case.q0[0] for c in bad})
    return Claim(
        "Sec. V",
        "Runs from points near C and G with q04 = ±10 do not converge either",
        f"converge: {', '.join(ok) or 'none'}; do not: "
        f"{', '.join(c.case.label for c in bad) or 'none'}",
        "of the starts (q01, 0, 0, ±10) tried, only q01 ∈ {"
        + ", ".join(f"{v:g}" for v in failing_q01)
        + "} fail; the paper does not list its points",
        pred.no_convergence({c.case.label: c.status for c in r.near_points}),
    )


def _iteration_counts(r) -> list[Claim]:
    """One claim per figure of a converging run: its iteration count and final error."""
    converging_in_paper = [y["point"] for y in r.rows if y["paper_iterations"] is not None]
    return [
        Claim(
            f"Fig. {2 + converging_in_paper.index(x['point'])}",
            f"Point {x['point']}: {x['paper_iterations']} iterations, final error "
            f"{x['paper_error']:g}",
            f"{x['status']}, {x['iterations']} iterations, error {_g(x['error'], 6)} "
            f"(verified {_g(x['verified_error'], 3)})",
            f"{x['iterations'] - x['paper_iterations']:+d} iterations; both errors below "
            f"{PAPER_TOL:g} (see the iteration-count study)",
            pred.iteration_count(x["status"], x["iterations"], x["paper_iterations"]),
        )
        for x in r.rows
        if x["paper_iterations"] is not None
    ]


def _final_errors(r, converged: list[dict]) -> Claim:
    """The final task-space errors, ours and the paper's, against the tolerance."""
    band = (1.0 - PAPER_GAMMA) * PAPER_TOL
    ours = [x["error"] for x in converged]
    verified = [x["verified_error"] for x in converged]
    theirs = [x["paper_error"] for x in r.rows if x["paper_error"] is not None]
    return Claim(
        "Figs. 2–7",
        f"Final task-space errors below the tolerance {PAPER_TOL:g}",
        f"ours in [{_g(min(ours), 3)}, {_g(max(ours), 3)}] (re-integrated: up to "
        f"{_g(max(verified), 3)}), the paper's in [{_g(min(theirs), 3)}, {_g(max(theirs), 3)}]",
        f"both lie in [(1 − γ)·tol, tol) = [{_g(band, 2)}, {PAPER_TOL:g}), the band a "
        "contraction by 1 − γ per iteration ends in",
        pred.below_tolerance(max(ours + verified + theirs), PAPER_TOL),
    )


def _smoothness(converged: list[dict]) -> Claim:
    """Whether the error decreases at every iteration of the converging runs."""
    jumps, worst = [], 0.0
    for x in converged:
        h = x["solution"].error_history
        ratio = h[1:] / h[:-1]
        if ratio.size:
            worst = max(worst, float(np.max(ratio)))
        if np.any(ratio > 1.0):
            k = int(np.argmax(ratio))
            jumps.append(f"{x['point']} (×{_g(float(ratio[k]), 3)} at iteration {k + 1})")
    return Claim(
        "Sec. VII",
        "The algorithm converges in a very smooth way (away from C, G)",
        "the error grows at one iteration in: " + (", ".join(jumps) or "none"),
        "where λ10 must change sign, one Euler step jumps across λ10 = 0 and the error "
        "grows before it decays",
        pred.monotone(worst),
    )


def _figures() -> Claim:
    """The figures, which the text extraction does not contain."""
    return Claim(
        "Figs. 1–9",
        "The figures themselves",
        "fig1.png … fig9.png drawn from our runs",
        "the text extraction has no figures; only their captions can be compared",
        pred.figures(),
    )


def _properties(r) -> list[Claim]:
    """The properties of J# and of the augmenting map, checked pointwise and along runs."""
    p = r.pointwise
    points = [p["lam0"], *p["random"]]
    out = _identity_and_annihilation(r) if r.study_cases else []
    out += [
        _paper_route(p),
        _closed_form_inverse(p, points),
        _augmenting_map_regular(p, points),
        _u1_zero_singular(p, points),
    ]
    if r.study_cases:
        out += _invariance(r)
    if r.loops:
        out.append(_repeatability(r))
    return out


def _identity_and_annihilation(r) -> list[Claim]:
    """Properties (14) and (15) of J# along the converging Euler runs."""
    euler = [c for c in r.study_cases if c.case.reading.name == "euler"]
    good = [c for c in euler if c.status == "converged"]
    identity = max(c.residuals[0] for c in good)
    annihilation = max(c.residuals[1] for c in good)
    worst = max(c.residuals[0] for c in euler)
    beta = [max(c.residual_scales[i] for c in good) for i in (0, 1)]
    return [
        Claim(
            "eq. (14)",
            "Identity property J J# = I",
            f"max |J J# − I| along the converging runs {_g(identity, 2)} (C, G included: "
            f"{_g(worst, 2)}); round-off scale β = max ‖J‖‖F‖‖E⁻¹‖ = {_g(beta[0], 3)}",
            "round-off; larger only where E is nearly singular",
            pred.roundoff_identity(
                identity,
                pred.roundoff_bound(8, beta[0]),
                "max |J J# − I| along the converging runs",
                "max ‖J‖‖F‖‖E⁻¹‖ along them",
            ),
        ),
        Claim(
            "eq. (15)",
            "Annihilation property DH J# = 0",
            f"max |DH J#| along the converging runs {_g(annihilation, 2)}; round-off scale "
            f"β = max ‖DH‖‖F‖‖E⁻¹‖ = {_g(beta[1], 3)}",
            "round-off",
            pred.roundoff_identity(
                annihilation,
                pred.roundoff_bound(8, beta[1]),
                "max |DH J#| along the converging runs",
                "max ‖DH‖‖F‖‖E⁻¹‖ along them",
            ),
        ),
    ]


def _paper_route(p: dict) -> Claim:
    """J and E by the paper's route (Φ, B, quadrature) against the solver's."""
    route = p["paper_route"]
    return Claim(
        "eqs. (4), (25), (28)",
        "J = C(T)∫Φ(T,s)B(s)P(s)ds and E = ∫Φ(T,t)B(t)F(t)dt, the paper's route",
        f"J and E by Φ(T,t), B(t) and Simpson's rule against the solver's sensitivities "
        f"and J F: max relative difference {_g(route['max_rel_J'], 2)} (J), "
        f"{_g(route['max_rel_E'], 2)} (E); integration-error bounds {_g(route['error_J'], 2)}"
        f" (J), {_g(route['error_E'], 2)} (E)",
        "the two routes are both fourth order and agree to the integration accuracy",
        pred.routes_agree(
            dict(J=route["max_rel_J"], E=route["max_rel_E"]),
            dict(J=route["error_J"], E=route["error_E"]),
        ),
    )


def _closed_form_inverse(p: dict, points: list[dict]) -> Claim:
    """The closed form F E⁻¹ (26) against the generic extended Jacobian inverse."""
    random = p["random"]
    closed = max(x["closed_vs_generic"] for x in points)
    beta = max(max(x["cond_E"], x["cond_Jbar"]) for x in points)
    return Claim(
        "eq. (26)",
        "F E⁻¹ is the extended Jacobian inverse J̄⁻¹(η, 0) of eq. (13)",
        f"max relative difference {_g(p['lam0']['closed_vs_generic'], 2)} at λ0, "
        f"{_g(max(x['closed_vs_generic'] for x in random), 2)} at random configurations; "
        f"max condition number of E and J̄ {_g(beta, 3)}",
        "the closed form and the generic p × p inverse agree to round-off",
        pred.roundoff_identity(
            closed,
            pred.roundoff_bound(8, beta),
            "max relative difference of the two inverses",
            "the largest condition number of E and of J̄ = (J; DH)",
        ),
    )


def _augmenting_map_regular(p: dict, points: list[dict]) -> Claim:
    """The augmenting map (19) has a full-rank derivative DH (eq. 20)."""
    random = p["random"]
    rank_tol = max(x["sigma_max_DH"] for x in points) * 8 * 2 * pred.UNIT_ROUNDOFF
    return Claim(
        "eq. (20)",
        "The augmenting map (19) is non-singular",
        f"σ_min(DH) = {_g(p['lam0']['sigma_DH'], 3)} at λ0, ≥ "
        f"{_g(min(x['sigma_DH'] for x in random), 3)} at random configurations",
        "DH has full rank p − r: its quotient block is diagonal with entries 1/√(λi0² + ε) > 0",
        pred.full_rank(min(x["sigma_DH"] for x in points), rank_tol),
    )


def _u1_zero_singular(p: dict, points: list[dict]) -> Claim:
    """Configurations with u1 ≡ 0: J singular and det E zero."""
    z = p["u1_zero"]
    return Claim(
        "Sec. IV, VI",
        "Configurations with u1 ≡ 0 are singular, and det E vanishes there",
        f"at λ1 = 0: rank J = {int(z['rank_J'])}, σ_min(J) = {_g(z['sigma_J'], 2)} (bound "
        f"{_g(_j_bound(z), 2)}), det E = {_g(z['det_E'], 2)} (bound {_g(_det_bound(z), 2)}); "
        f"at λ0 and 5 random λ: rank "
        f"{', '.join(sorted({str(int(x['rank_J'])) for x in points}))}",
        "with u1 ≡ 0 the q4 row of J vanishes",
        pred.singular_where_u1_vanishes(z["sigma_J"], _j_bound(z), z["det_E"], _det_bound(z)),
    )


def _keeps_sign(c) -> bool:
    lam10 = c.lam10[np.isfinite(c.lam10)]
    return bool(np.all(np.sign(lam10) == np.sign(lam10[0])))


def _theta_error(c) -> float:
    """``max |‖e(θ)‖/(‖e0‖e^(−γθ)) − 1|`` along a flow run: the exact flow gives 0."""
    norms = np.linalg.norm(c.errors, axis=1)
    theta = np.arange(norms.size) * c.case.reading.dtheta
    return float(np.max(np.abs(norms / (norms[0] * np.exp(-PAPER_GAMMA * theta)) - 1.0)))


def _invariance(r) -> list[Claim]:
    flow = [c for c in r.study_cases if c.case.reading.name == "flow"]
    regular = [c for c in flow if c.status == "converged" and _keeps_sign(c)]
    crossing = [c.case.label for c in flow if c.status == "converged" and not _keeps_sign(c)]
    stopped = [c.case.label for c in flow if c.status != "converged"]
    drift = max((c.h_drift for c in regular), default=float("nan"))
    theta = max((_theta_error(c) for c in regular), default=float("nan"))
    floor = pred.roundoff_bound(max((c.steps for c in regular), default=1), 1.0)
    euler = [c for c in r.study_cases if c.case.reading.name == "euler"]
    flips = [c.case.label for c in euler if c.h_drift > 1.0]
    steps = max(c.steps for c in euler)
    return [
        Claim(
            "eqs. (15), (31)",
            "H is a first integral of the flow (10)",
            f"flow (RK4 in θ, Δθ = 0.5): max relative drift of H {_g(drift, 2)} from "
            f"{', '.join(c.case.label for c in regular) or 'none'}, θ-integration error "
            f"{_g(theta, 2)}; λ10 changes sign (a θ step across λ10 = 0, where (10) is not "
            f"defined) from {', '.join(crossing) or 'none'}; the flow stops singular from "
            f"{', '.join(stopped) or 'none'}",
            "drift at the level of the θ-integration error wherever the flow is defined",
            pred.first_integral(drift, max(theta, floor)),
        ),
        Claim(
            "Sec. VI",
            "H stays invariant during the operation of the algorithm (used for eq. 31)",
            f"Euler steps, γ = {PAPER_GAMMA:g}: relative drift of H "
            f"{_g(min(c.h_drift for c in euler), 2)} at every point (the u2 part, as λ20 "
            f"is comparable to √ε), and a sign flip (drift ≈ 2) from {', '.join(flips) or 'none'}",
            "the discrete steps leave the level set; where λ10 must cross 0 a step jumps "
            "over it and H changes sign",
            pred.invariant_under_steps(
                max(c.h_drift for c in euler), pred.roundoff_bound(steps, 1.0)
            ),
        ),
    ]


def _repeatability(r) -> Claim:
    from ..experiment import PAPER_EPS
    from .iteration import augmenting_map
    from .study import _paper_basis

    def case(name):
        return next(c for c in r.loops if c.case.reading.name == name)

    def gap(name):
        c = case(name)
        return float(np.linalg.norm(np.array(c.lam) - np.array(c.case.lam0)))

    def H(lam):
        return augmenting_map(_paper_basis(), np.asarray(lam, float), PAPER_EPS, 0.5)

    flow = case("flow")
    dH = float(np.linalg.norm(H(flow.lam) - H(flow.case.lam0)))
    bound = r.pointwise["lam0"]["norm_Jbar_inv"] * (PAPER_TOL + dH)
    return Claim(
        "Sec. III, VII",
        "Repeatability: a closed task-space path gives a closed path of configurations",
        "loop K(λ0) → 0 → (0,0,0,5) → K(λ0) from A, ‖λ_end − λ0‖: extended "
        f"{_g(gap('flow'), 2)} (flow; ‖H(λ_end) − H(λ0)‖ = {_g(dH, 2)}, bound {_g(bound, 2)}), "
        f"{_g(gap('euler'), 2)} (Euler); pseudoinverse {_g(gap('flow-pseudo'), 2)} (flow), "
        f"{_g(gap('euler-pseudo'), 2)} (Euler)",
        "exact for the flow up to the tolerance; the Euler steps of the paper's algorithm "
        "keep it only approximately",
        pred.repeatable(gap("flow"), bound),
    )


def _iterations(r) -> list[Claim]:
    if not r.study_cases:
        return []
    rows = {x["point"]: x for x in r.rows}
    flow = {c.case.label: c for c in r.study_cases if c.case.reading.name == "flow"}
    dfe = [p for p in "DEF" if p in rows]
    blocked = [p for p in dfe if flow[p].status != "converged"]
    return [
        Claim(
            "Sec. V",
            "The algorithm converges from D, E and F",
            "Euler steps: "
            + ", ".join(f"{p} {rows[p]['status']} ({rows[p]['iterations']})" for p in dfe)
            + " iterations; the flow itself: "
            + ", ".join(f"{p} {flow[p].status}" for p in dfe),
            "λ10 must go from −5.2 to +7.07 or +10, across det E = 0; an Euler step jumps "
            f"over it, the flow from {', '.join(blocked) or 'none'} runs into it",
            pred.all_converge({p: rows[p]["status"] for p in dfe}),
        )
    ]


def to_json(claims: list[Claim]) -> list[dict]:
    """The content of ``claims.json``: one object per claim."""
    return [c.to_dict() for c in claims]
