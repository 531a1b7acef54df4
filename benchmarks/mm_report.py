"""The mobile manipulators' tables of ``benchmarks/mm_results.json`` (``make bench-mm``)."""

from __future__ import annotations

PEERS = (
    ("endoik", "endoik (L² × R³ pseudoinverse, γ = 1), fused CPU loop"),
    ("endoik_xla", "endoik, the same iteration as one XLA program"),
    ("casadi_ipopt", "CasADi + IPOPT (direct transcription)"),
    ("holonomic_dls", "holonomic DLS (base moves sideways)"),
)


def _num(x, fmt="{:.2f}") -> str:
    return "–" if x is None else fmt.format(x)


def render(results: dict) -> str:
    """The three peers: single-solve time, batch throughput, success, iterations."""
    p = results["problem"]
    lines = [
        f"`{p['system']}`, T = {p['T']:g}, RK4 with {p['rk4_steps']} steps, tol {p['tol']:g}, "
        f"{p['coefficients']} coefficients; {p['targets']} random reachable targets, a batch "
        f"of {p['batch']}.",
        "",
        "| peer | single solve, median ms | batch s | success (checked) | iterations median "
        "(max) |",
        "|---|---|---|---|---|",
    ]
    peers = dict(results["peers"])
    e = peers.get("endoik", {})
    if "single_xla" in e:  # the XLA row: the same runs, timed through XLA
        peers["endoik_xla"] = e | {"single": e["single_xla"], "batch": e["batch_xla"]}
    for key, label in PEERS:
        if key not in peers:
            continue
        r = peers[key]
        if "error" in r:
            lines.append(f"| {label} | not run: {r['error']} | | | |")
            continue
        batch = r.get("batch", {})
        lines.append(
            f"| {label} | {_num(r.get('single', {}).get('median_ms'), '{:.2f}')} | "
            f"{_num(batch.get('seconds'))} | {r.get('checked', '–')}/{p['targets']} "
            f"({_num(100 * r['success_rate'], '{:.1f}')} %) | "
            f"{_num(r['iterations_median'], '{:.0f}')} ({r['iterations_max']}) |"
        )
    ratio = results["ratios"].get("ipopt_over_endoik_single")
    met = results["targets_met"]
    xla = results["ratios"].get("ipopt_over_endoik_single_xla")
    same = e.get("fused_equals_xla")
    lines += [
        "",
        f"A single solve of endoik is {_num(ratio, '{:.1f}')}× faster than CasADi + IPOPT "
        f"(pinned to one core, same run); through XLA, {_num(xla, '{:.1f}')}×. "
        + (
            "The fused loop and XLA gave the same statuses and iteration counts on the whole "
            "batch. "
            if same
            else ("The fused loop and XLA differ on the batch. " if same is False else "")
        )
        + "Targets: success ≥ 99 % "
        f"{'met' if met['success_99_percent'] else 'missed'}; single solve ≥ 20× IPOPT "
        f"{'met' if met['single_20x_faster_than_ipopt'] else 'missed'}; 10,000 targets in "
        f"≤ 2 s {'met' if met['batch_10000_under_2s'] else 'missed'}.",
    ]
    return "\n".join(lines)


def render_comparison(results: dict) -> str:
    """The algorithms compared on each built-in, as the paper compares them."""
    lines = [
        "| system | γ | inverse | status | iterations | checked error | joint motion "
        "‖x − x_rest‖ | platform path |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results["comparison"]:
        lines.append(
            f"| `{r['system']}` | {r['gamma']:g} | {r['inverse']} | {r['status']} | "
            f"{r['iterations']} | {r['check_error']:.1e} ({'holds' if r['check'] else 'fails'})"
            f" | {r['joint_motion']:.3f} | {r['platform_path']:.3f} |"
        )
    return "\n".join(lines)
