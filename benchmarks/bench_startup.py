"""Start-up of the command line (``make bench-startup``): commands that compute nothing,
and the compilation cache of commands that do.

    python benchmarks/bench_startup.py [--repeats 9] [--cache-repeats 3]
        [--out benchmarks/startup_results.json]

Each command is run ``--repeats`` times as a fresh process; the medians are
reported with two baselines measured in the same run: the bare interpreter
(``python -c pass``) and ``import jax``, which a command that computes pays
and these should not. The target is 0.3 s for each command.

The commands that compute (``endoik solve``, ``endoik plan``) are run
``--cache-repeats`` times each way: with the persistent compilation cache off
(the baseline), cold (an empty cache folder each time) and warm (the folder a
cold run filled).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_SECONDS = 0.3

COMMANDS = {
    "endoik --version": ["--version"],
    "endoik --help": ["--help"],
    "endoik plan --help": ["plan", "--help"],
    "endoik solve --help": ["solve", "--help"],
    "endoik solve --bogus (refused)": ["solve", "--bogus"],
    "endoik plan --time-limit x (refused)": ["plan", "--time-limit", "x", "bay-parking"],
}


COMPUTING = {
    "endoik solve --q0 10,0,0,0": ["solve", "--q0", "10,0,0,0", "--json"],
    "endoik plan bay-parking": ["plan", "bay-parking", "--json"],
}


def _median_seconds(argv: list[str], repeats: int, env=None) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run(
            argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False, env=env
        )
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _cache_seconds(argv: list[str], repeats: int) -> dict:
    """Median seconds with the cache off, cold (an empty folder each run) and warm."""
    import os
    import tempfile

    def env(where):
        return dict(os.environ, ENDOIK_CACHE_DIR=where)

    out = dict(off=_median_seconds(argv, repeats, env("off")))
    cold = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            folder = str(Path(tmp) / f"cold{i}")
            cold.append(_median_seconds(argv, 1, env(folder)))
        out["cold"] = statistics.median(cold)
        out["warm"] = _median_seconds(argv, repeats, env(folder))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--cache-repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "startup_results.json"))
    args = ap.parse_args(argv)
    entry = [sys.executable, "-c", "import sys; from endoik.cli import main; main(sys.argv[1:])"]
    rows = {
        "python -c pass (baseline)": _median_seconds([sys.executable, "-c", "pass"], args.repeats),
        "import jax (baseline)": _median_seconds(
            [sys.executable, "-c", "import jax"], args.repeats
        ),
    }
    for name, extra in COMMANDS.items():
        rows[name] = _median_seconds(entry + extra, args.repeats)
    worst = max(v for k, v in rows.items() if "baseline" not in k)
    cache = {
        name: _cache_seconds(entry + extra, args.cache_repeats) for name, extra in COMPUTING.items()
    }
    results = dict(
        machine=dict(
            cores=len(__import__("os").sched_getaffinity(0)), python=platform.python_version()
        ),
        repeats=args.repeats,
        median_seconds=rows,
        target_seconds=TARGET_SECONDS,
        worst_command_seconds=worst,
        target_met=worst <= TARGET_SECONDS,
        cache_repeats=args.cache_repeats,
        compilation_cache_seconds=cache,
    )
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    for name, seconds in rows.items():
        print(f"{name:<40} {seconds:6.3f} s")
    print(f"worst command {worst:.3f} s (target {TARGET_SECONDS} s)")
    for name, t in cache.items():
        print(f"{name:<40} off {t['off']:.2f} s, cold {t['cold']:.2f} s, warm {t['warm']:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
