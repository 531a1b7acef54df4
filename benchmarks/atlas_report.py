"""The 4096 × 4096 atlas table of the atlas guide, from ``benchmarks/atlas_results.json``
(``make bench-atlas-full`` writes it)."""

from __future__ import annotations


def render(results: dict) -> str:
    lines = [
        "| run | whole process | start-up | sweep | of it steady | points/s in the sweep "
        "| points | converged |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for i, r in enumerate(results["runs"], 1):
        lines.append(
            f"| {i} | {r['process_seconds']:.1f} s | {r['startup_seconds']:.1f} s "
            f"| {r['sweep_seconds']:.1f} s | {r['steady_seconds']:.1f} s "
            f"| {r['points_per_second']:,.0f} | {r['points']:,} "
            f"| {100 * r['converged_fraction']:.2f} % |"
        )
    verdict = "met in every run" if results["target_met"] else "**not met** in every run"
    lines += [
        "",
        f"`{results['command']}` on {results['runs'][0]['workers']} workers and "
        f"{results['machine']['cores']} cores; median {results['median_process_seconds']:.1f} s "
        f"for the whole process (target under {results['target_seconds']:g} s: {verdict}); "
        f"the store takes {results['runs'][0]['store_bytes'] / 1e6:,.0f} MB.",
    ]
    return "\n".join(lines)
