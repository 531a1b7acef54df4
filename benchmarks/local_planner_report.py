"""The local-planner table of the exact-map guide, from
``benchmarks/local_planner_results.json``."""

from __future__ import annotations


def render(results: dict) -> str:
    lines = [
        "| planner | solved | connections per run | µs per connection | "
        "of which solve and motion µs | valid |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in results["planners"].items():
        inner = r.get("us_in_solve_and_motion")
        lines.append(
            f"| {name} | {r['solved']}/{r['runs']} | {r['connections_per_run']:.0f} | "
            f"{r['us_per_connection']:.1f} | {'–' if inner is None else f'{inner:.1f}'} | "
            f"{100 * r['valid_fraction']:.1f} % |"
        )
    verdict = "met" if results["target_met"] else "missed"
    lines += [
        "",
        f"An endoik connection costs {results['endoik_over_reeds_shepp']:.2f} times a "
        f"Reeds–Shepp one (target ≤ 1: {verdict}); medians of {results['runs']} planning "
        f"runs of {results['seconds_per_run']:g} s each, both planners in the same run, on "
        f"{results['machine']['cores']} cores.",
    ]
    return "\n".join(lines)
