"""The peer, throughput and target tables of the performance page, from
``benchmarks/results.json`` (``make bench-peers`` writes it; the documentation build
renders it)."""

from __future__ import annotations

import statistics

TARGETS = {
    "faster_than_casadi": 1.0,  # single solve at γ = 1 against the fastest CasADi configuration
    "ratio_to_ipopt": 10.0,  # single RK4 solve at γ = 1 against CasADi + IPOPT
    "paper_ms": 10.0,  # a solve at the paper's settings
    "throughput": 20_000.0,  # RK4 batch solves per second at γ = 1
    "compile_s": 5.0,  # compilation for a new problem shape
    "exact_ratio_to_ipopt": 50.0,  # single solve with the exact map against CasADi + IPOPT
    "exact_throughput": 500_000.0,  # exact-map batch solves per second
}
"""The targets the tables are judged against (inputs, not measurements)."""

IPOPT = "CasADi + IPOPT"
SQP = "CasADi sqpmethod"
QRQP = "CasADi sqpmethod (qrqp)"
PAPER = "endoik γ = 0.2 (paper)"
SINGLE = "endoik γ = 1"
NO_HISTORIES = "endoik γ = 1, no histories"
BATCH = "endoik batch of 8, γ = 1"
EXACT = "endoik exact γ = 1, no hist."
EXACT_BATCH = "endoik exact batch 8, γ = 1"
EXACT_XLA = "endoik exact γ = 1, no hist., XLA"
EXACT_BATCH_XLA = "endoik exact batch 8, γ = 1, XLA"


def render(results: dict) -> str:
    m = results["machine"]
    lines = [
        f"From `benchmarks/results.json`: {m['cores']} cores, {m['processor']}, Python "
        f"{m['python']}, JAX {m['jax']} on the {m['backend']}.",
        "",
        "| solver | build s | converged /8 | median ms | × fastest peer "
        "| max re-integrated error |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for s in results["solvers"]:
        lines.append(
            f"| {s['name']} | {s['build_s']:.2f} | {s['converged']} | {s['median_ms']:.3f} "
            f"| {s['ratio_to_fastest_peer']:.2f} | {s['max_reintegrated_error']:.1e} |"
        )
    return "\n".join(lines)


def render_throughput(results: dict) -> str:
    """Solves per second of batches (γ = 1, ``record=False``, random initial states
    ``(x, 0, 0, y)`` in the disk of radius 10, each size in a fresh process)."""
    lines = [
        "| states | integrator | threads | solves/s | memory peak | converged |",
        "|---:|---|---:|---:|---:|---:|",
    ]
    for r in results.get("throughput") or []:
        integrator = r["integrator"]
        if integrator == "exact":
            integrator += ", fused kernel" if r.get("path") == "fused" else ", XLA"
        lines.append(
            f"| {r['states']:,} | {integrator} | {r['threads']} "
            f"| {r['solves_per_s']:,.0f} | {r['memory_peak_mb']:,.0f} MB | {r['converged']:,} |"
        )
    return "\n".join(lines)


def _solvers(results: dict) -> dict:
    return {s["name"]: s for s in results["solvers"]}


def _ms(solver: dict | None) -> str:
    return "–" if solver is None else f"{solver['median_ms']:.3f} ms"


def _ratio(slow: dict | None, fast: dict | None) -> float | None:
    if slow is None or fast is None:
        return None
    return slow["median_ms"] / fast["median_ms"]


def _times(x: float | None) -> str:
    return "–" if x is None else f"{x:.1f}×"


def _verdict(met: bool | None, otherwise: str = "**no**") -> str:
    return "–" if met is None else ("yes" if met else otherwise)


def _batches(results: dict, exact: bool, path: str = "fused") -> list[dict]:
    """Throughput rows on every thread of the run, of the RK4 or the exact map (the exact
    map's through the fused kernel, or with ``path="xla"`` through the XLA program)."""
    rows = results.get("throughput") or []
    if not rows:
        return []
    threads = max(r["threads"] for r in rows)
    return [
        r
        for r in rows
        if r["threads"] == threads
        and (r["integrator"] == "exact") == exact
        and (not exact or r.get("path", "xla") == path)
    ]


def _span(values: list[float], fmt: str = "{:,.0f}") -> str:
    if not values:
        return "–"
    lo, hi = min(values), max(values)
    return (
        fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}–{fmt.format(hi)}"
    )


def render_targets(results: dict) -> str:
    """The targets of the RK4 solver, judged on this run."""
    s = _solvers(results)
    ipopt, single = s.get(IPOPT), s.get(SINGLE)
    casadi = [x for x in (s.get(SQP), s.get(QRQP)) if x is not None]
    fastest = min((x["median_ms"] for x in casadi), default=None)
    against = " and ".join(
        f"{_ms(x)} (`{'qrqp' if x['name'] == QRQP else 'sqpmethod'}`, {x['converged']}/8)"
        for x in casadi
    )
    faster = None if single is None or fastest is None else single["median_ms"] < fastest
    ratio = _ratio(ipopt, single)
    ratio_ok = None if ratio is None else ratio >= TARGETS["ratio_to_ipopt"]
    paper = s.get(PAPER)
    paper_ok = None if paper is None else paper["median_ms"] <= TARGETS["paper_ms"]
    rk4 = _batches(results, exact=False)
    exact = _batches(results, exact=True)
    rates = "; ".join(f"{r['solves_per_s']:,.0f} ({r['states']:,} states)" for r in rk4) or "–"
    rates_ok = bool(rk4) and all(r["solves_per_s"] >= TARGETS["throughput"] for r in rk4)
    builds = [x["build_s"] for x in results["solvers"] if x["kind"] == "endoik"]
    builds_ok = bool(builds) and max(builds) <= TARGETS["compile_s"]
    lines = [
        "| target | this run | met |",
        "|---|---|---|",
        f"| single solve at γ = 1 faster than the fastest CasADi configuration "
        f"| {_ms(single)} against {against or '–'} | {_verdict(faster)} |",
        f"| single solve at γ = 1 at least {TARGETS['ratio_to_ipopt']:g}× faster than "
        f"CasADi + IPOPT | RK4: {_times(ratio)} ({_times(_ratio(ipopt, s.get(NO_HISTORIES)))} "
        f"without histories, {_times(_ratio(ipopt, s.get(BATCH)))} per point in a batch of 8); "
        f"exact map: {_times(_ratio(ipopt, s.get(EXACT)))}, "
        f"{_times(_ratio(ipopt, s.get(EXACT_BATCH)))} per point in a batch of 8 "
        f"| {_verdict(ratio_ok, '**no** for a single RK4 solve')} |",
        f"| paper's settings (γ = 0.2) ≤ {TARGETS['paper_ms']:g} ms | {_ms(paper)} pinned "
        f"| {_verdict(paper_ok)} |",
        f"| batch throughput ≥ {TARGETS['throughput']:,.0f} solves/s at γ = 1 | {rates} with "
        f"RK4; {_span([r['solves_per_s'] for r in exact])} exact "
        f"| {'yes in this run' if rates_ok else '**no**'} |",
        f"| compilation for a new problem shape ≤ {TARGETS['compile_s']:g} s "
        f"| {_span(builds, '{:.1f}')} s per configuration | {_verdict(builds_ok)} |",
    ]
    return "\n".join(lines)


def _rate(rows: list[dict]) -> str:
    """The median rate of the runs of one size (their span when there are several)."""
    if not rows:
        return "–"
    rates = [r["solves_per_s"] for r in rows]
    peak = max(r["memory_peak_mb"] for r in rows)
    span = f" ({_span(rates)} in {len(rates)} runs)" if len(rates) > 1 else ""
    return f"{statistics.median(rates):,.0f} /s{span}, {peak:,.0f} MB"


def render_exact(results: dict) -> str:
    """RK4(100) against the exact end-point map, through XLA and the fused kernel, in the
    same run."""
    s = _solvers(results)
    ipopt = s.get(IPOPT)
    lines = [
        "| what | RK4(100) | exact, XLA | exact, fused kernel | fused over XLA |",
        "|---|---:|---:|---:|---:|",
        f"| the eight points, γ = 1, no histories, pinned (CasADi + IPOPT {_ms(ipopt)} in "
        f"that run) | {_ms(s.get(NO_HISTORIES))} | {_ms(s.get(EXACT_XLA))} "
        f"| {_ms(s.get(EXACT))} | {_times(_ratio(s.get(EXACT_XLA), s.get(EXACT)))} |",
        f"| the eight points as one batch, per point, pinned | {_ms(s.get(BATCH))} "
        f"| {_ms(s.get(EXACT_BATCH_XLA))} | {_ms(s.get(EXACT_BATCH))} "
        f"| {_times(_ratio(s.get(EXACT_BATCH_XLA), s.get(EXACT_BATCH)))} |",
    ]
    groups = [_batches(results, exact=False), _batches(results, True, "xla")]
    groups.append(_batches(results, exact=True))
    by_size = [{} for _ in groups]
    for group, table in zip(groups, by_size, strict=True):
        for r in group:
            table.setdefault(r["states"], []).append(r)
    for states in sorted(set().union(*by_size)):
        rows = [table.get(states, []) for table in by_size]
        xla, fused = (
            statistics.median(r["solves_per_s"] for r in x) if x else None for x in rows[1:]
        )
        ratio = _times(fused / xla) if xla and fused else "–"
        cells = " | ".join(_rate(r) for r in rows)
        lines.append(f"| {states:,} random states, γ = 1, fresh processes | {cells} | {ratio} |")
    return "\n".join(lines)


def render_exact_targets(results: dict) -> str:
    """The targets of the exact end-point map, judged on this run."""
    s = _solvers(results)
    ipopt, exact, batch = s.get(IPOPT), s.get(EXACT), s.get(EXACT_BATCH)
    ratio = _ratio(ipopt, exact)
    ratio_ok = None if ratio is None else ratio >= TARGETS["exact_ratio_to_ipopt"]
    rates = [r["solves_per_s"] for r in _batches(results, exact=True)]
    rates_ok = bool(rates) and min(rates) >= TARGETS["exact_throughput"]
    xla = [r["solves_per_s"] for r in _batches(results, True, "xla")]
    cores = results["machine"]["cores"]
    lines = [
        "| target | this run | met |",
        "|---|---|---|",
        f"| single solve ≥ {TARGETS['exact_ratio_to_ipopt']:g}× faster than CasADi + IPOPT "
        f"(same run) | {_times(ratio)} ({_ms(exact)} against {_ms(ipopt)}); "
        f"{_times(_ratio(ipopt, batch))} per point in a batch of 8 | {_verdict(ratio_ok)} |",
        f"| batch ≥ {TARGETS['exact_throughput']:,.0f} solves/s in every run | {_span(rates)} "
        f"solves/s on {cores} cores in {len(rates)} runs (XLA: {_span(xla)}) "
        f"| {_verdict(rates_ok)} |",
    ]
    return "\n".join(lines)
