"""The peer and throughput tables of the performance page, from ``benchmarks/results.json``
(``make bench-peers`` and ``make bench`` write it; the documentation build renders it)."""

from __future__ import annotations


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
        lines.append(
            f"| {r['states']:,} | {r['integrator']} | {r['threads']} "
            f"| {r['solves_per_s']:,.0f} | {r['memory_peak_mb']:,.0f} MB | {r['converged']:,} |"
        )
    return "\n".join(lines)
