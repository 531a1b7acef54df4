"""The start-up table of the performance page, from ``benchmarks/startup_results.json``."""

from __future__ import annotations


def render(results: dict) -> str:
    lines = ["| command | median s |", "|---|---|"]
    for name, seconds in results["median_seconds"].items():
        lines.append(f"| `{name}` | {seconds:.3f} |")
    verdict = "met" if results["target_met"] else "missed"
    lines += [
        "",
        f"Slowest command {results['worst_command_seconds']:.3f} s against the target of "
        f"{results['target_seconds']:g} s: {verdict} (medians of {results['repeats']} fresh "
        f"processes on {results['machine']['cores']} cores).",
    ]
    return "\n".join(lines)
