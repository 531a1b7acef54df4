"""The scale table of the planning page, from ``benchmarks/scale_results.json``
(``make bench-scale``)."""

from __future__ import annotations


def _num(x, fmt="{:.2f}") -> str:
    return "–" if x is None else fmt.format(x)


def render(results: dict) -> str:
    lines = [
        "| scene | pieces | status | planning s | compile s | front end s | iterations "
        "| s per iteration | path m | gear changes | ∫w² dt | w sign changes "
        "| OMPL path m | path / OMPL |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results["rows"]:
        o = r.get("ompl") or {}
        ratio = None
        if r.get("path_length") and o.get("path_length") and o.get("exact"):
            ratio = r["path_length"] / o["path_length"]
        lines.append(
            "| "
            + " | ".join(
                [
                    f"`{r['scene']}`",
                    str(r["pieces"]),
                    r["status"],
                    _num(r["seconds"]),
                    _num(r["compile_seconds"]),
                    _num(r["front_end_seconds"]),
                    str(r["iterations"]),
                    _num(r["seconds_per_iteration"], "{:.3f}"),
                    _num(r["path_length"], "{:.1f}"),
                    str(r["reversals"]),
                    _num(r.get("steering_effort")),
                    str(r.get("steering_sign_changes", "–")),
                    _num(o.get("path_length") if o.get("exact") else None, "{:.1f}"),
                    _num(ratio),
                ]
            )
            + " |"
        )
    m = results["machine"]
    lines += [
        "",
        f"One run on {m['cores']} cores (Python {m['python']}); planning time is the "
        "second plan of the scene in the process, compilation excluded; the compilation "
        "is the first plan's.",
    ]
    return "\n".join(lines)
