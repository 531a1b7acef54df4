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


def render_cache(results: dict) -> str:
    """The commands that compute, with the compilation cache off, cold and warm."""
    cache = results.get("compilation_cache_seconds")
    if not cache:
        return "Not measured yet: run `make bench-startup`."
    lines = ["| command | cache off s | cold s | warm s | warm / off |", "|---|---|---|---|---|"]
    for name, t in cache.items():
        lines.append(
            f"| `{name}` | {t['off']:.2f} | {t['cold']:.2f} | {t['warm']:.2f} | "
            f"{t['warm'] / t['off']:.2f} |"
        )
    lines += [
        "",
        f"Medians of {results['cache_repeats']} fresh processes each way on "
        f"{results['machine']['cores']} cores; cold runs start from an empty cache folder.",
    ]
    return "\n".join(lines)
