"""Pin the whole process to one CPU core: for loops of small single solves.

A single solve of a small problem is bound by the runtime's cost per kernel,
not by arithmetic. XLA's CPU runtime runs the solver's outer loop on a thread
pool, so every iteration hands work between threads. Where waking a thread on
another core is slow (small virtual machines), the hand-offs dominate. On the
2-core machine of docs/benchmarks.md, a process started
pinned to one core (``taskset -c 0``) solved 2–4× faster. Pinning a running
process with this function made its later solves 1.1–2.1× faster in three
runs.

:func:`pin_to_one_core` is an explicit opt-in and is never called by endoik
itself. It changes the affinity of every thread of the process, JAX's thread
pool included, and threads started later inherit it. Large batches want every
core, so do not pin a process that solves them.
"""

from __future__ import annotations

import os

from .errors import InputError


def pin_to_one_core(core: int | None = None) -> int:
    """Pin every thread of this process to one core, and return that core.

    Parameters
    ----------
    core : int, optional
        A core this process may run on (default: the last one).

    Raises
    ------
    InputError
        ``core`` is not one of the allowed cores, or the platform cannot pin
        threads (Linux only).
    """
    if not hasattr(os, "sched_setaffinity") or not os.path.isdir("/proc/self/task"):
        raise InputError("platform", "Linux (thread affinity through sched_setaffinity)")
    allowed = sorted(os.sched_getaffinity(0))
    if core is None:
        core = allowed[-1]
    if not isinstance(core, int) or isinstance(core, bool) or core not in allowed:
        raise InputError("core", f"one of the cores this process may use {allowed}", core)
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), {core})
        except (ProcessLookupError, PermissionError):  # a thread that has just ended
            continue
    return core
