"""The perturbed-start and slot tables of the planning page, from
``benchmarks/perturbed/plan_results.json`` (rendered by the documentation build)."""

from __future__ import annotations

from endoik.apps.gallery import cell


def render(results: dict) -> str:
    """Markdown: one row per scene (perturbed starts), then the slot study."""
    lines = [
        "| scene | converged | median s | median path m | median reversals | failures |",
        "|---|---|---|---|---|---|",
    ]
    for name, scene in results["scenes"].items():
        p = scene.get("perturbed")
        if not p:
            continue
        failures = ", ".join(f"{p['failures'].count(f)} × {f}" for f in sorted(set(p["failures"])))
        lines.append(
            f"| `{name}` | {p['successes']}/{p['starts']} | {cell(p['median_seconds'])} "
            f"| {cell(p['median_path_length'], 1)} | {cell(p['median_reversals'], 0)} "
            f"| {failures or '–'} |"
        )
    study = results.get("slot_study")
    if study and study.get("rows"):
        lines += [
            "",
            "Parallel slot shortened to a ratio of the car's length (`parallel-parking`):",
            "",
            "| slot / car length | status | path m | reversals | clearance m | s |",
            "|---|---|---|---|---|---|",
        ]
        for r in study["rows"]:
            lines.append(
                f"| {r['ratio']:g} | {r['status']} | {cell(r.get('path_length'), 1)} "
                f"| {cell(r.get('reversals'))} | {cell(r.get('min_clearance'), 3)} "
                f"| {cell(r.get('seconds'), 1)} |"
            )
        lines += ["", f"Shortest slot parked in: {cell(study.get('shortest'))} car lengths."]
    machine = results.get("machine", {})
    lines += ["", f"Machine: {machine.get('cores', '?')} cores; times exclude compilation."]
    return "\n".join(lines)
