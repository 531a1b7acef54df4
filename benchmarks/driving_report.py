"""The planning page's tables of ``benchmarks/driving_results.json`` (``make bench-driving``):
the smoothing off and on, the parking moves off and on."""

from __future__ import annotations


def _num(x, fmt="{:.2f}") -> str:
    return "–" if x is None else fmt.format(x)


def _cells(r: dict) -> list[str]:
    return [
        r["status"],
        _num(r.get("seconds")),
        _num(r.get("path_length"), "{:.1f}"),
        str(r.get("reversals", "–")),
        _num(r.get("steering_effort"), "{:.3f}"),
        _num(r.get("acceleration_effort"), "{:.3f}"),
        str(r.get("steering_sign_changes", "–")),
    ]


def render(results: dict) -> str:
    """The smoothing's table and its summary."""
    head = "status | s | path m | gear changes | ∫w² dt | ∫(dv/dt)² dt | w sign changes"
    off, on = head.replace(" | ", " | off: "), head.replace(" | ", " | on: ")
    lines = [
        f"| scene | off: {off} | on: {on} |",
        "|---|" + "---|" * 14,
    ]
    for row in results["smoothing"]:
        lines.append(
            "| " + " | ".join([f"`{row['scene']}`", *_cells(row["off"]), *_cells(row["on"])]) + " |"
        )
    s = results.get("smoothing_summary") or {}
    if s.get("scenes"):
        lines += [
            "",
            f"On the {s['scenes']} scenes both converged: the median ratio of the steering "
            f"effort on to off is {_num(s['median_effort_ratio'])}, {s['halved']} of them at "
            f"most half; {s['longer']} with a path more than 1 % longer; the median planning "
            f"time {_num(s['median_seconds_off'])} s off and {_num(s['median_seconds_on'])} s on; "
            f"the most sign changes of the steering rate in a part "
            f"{s['most_sign_changes_off']} off and {s['most_sign_changes_on']} on "
            f"(time limit {results['time_limit']:g} s, "
            f"on {results['machine'].get('cores', '?')} cores).",
        ]
    return "\n".join(lines)


def render_parking(results: dict) -> str:
    """The slot study with the parking moves off and on."""
    lines = [
        "| slot (car lengths) | off: status | s | front end s | gear changes | path m "
        "| on: status | s | front end s | gear changes | path m |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in results["parking"]:
        cells = [f"{row['ratio']:g}"]
        for side in ("off", "on"):
            r = row[side]
            cells += [
                r["status"],
                _num(r.get("seconds")),
                _num(r.get("front_end_seconds")),
                str(r.get("reversals", "–")),
                _num(r.get("path_length"), "{:.1f}"),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
