"""Sizes a solve can run with: hard caps and an estimate of its memory.

A problem is refused up front, before anything is allocated, when one of its
sizes exceeds a hard cap or when the estimated memory of a solve exceeds the
memory the machine has available.  Both :meth:`endoik.Problem.create` and the
command line use :func:`check_problem`, so they refuse the same sizes.

**The estimate.**  With ``n`` states, ``m`` inputs, ``p`` coefficients, ``K``
RK4 steps and ``B`` problems in a batch, a solve holds

- the basis tables ``P(t)`` on the grid and at the midpoints, and the
  trajectory, for ``K`` and for the ``2K`` steps of the verification:
  about ``40 K (m p + n + m)`` numbers (measured: 1.8 GB for the chained
  form with ``K = 300 000``, ``m p + n + m = 22``);
- the fused state ``Z = [q; Sᵀ]`` of shape ``(1 + p, n)`` per RK4 stage,
  with its tangents and the Jacobian: about ``16 B (1 + p) n`` numbers
  (measured: 1.0 GB in all for ``chained-2000``, ``p = 4001``);
- the ``p × p`` metric and the inverses: about ``2 p²`` numbers;

eight bytes each.  The constants are rounded up from peak resident memory
measured on solves of those sizes, so the estimate errs on the large side.

**Available memory** is ``$ENDOIK_MEMORY_LIMIT`` when set (bytes, or with a
suffix ``K``, ``M``, ``G``), else the smaller of the kernel's
``MemAvailable`` (or :mod:`psutil`'s, or the free physical pages) and the
room left under a cgroup memory limit.  A solve may use at most
:data:`MEMORY_FRACTION` of it.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError, brief

MAX_STEPS = 1_000_000
"""RK4 steps on ``[0, T]``; the verification integrates with twice as many."""

MAX_TRACKING_STEPS = 1_000_000
"""Steps of path tracking over all laps: each is one pass of the state equations,
and each keeps a configuration, so time and memory grow with their number."""

MAX_COEFFICIENTS = 10_000
"""Coefficients ``p`` of the basis (the size of ``λ``)."""

MAX_STATES = 1_000
"""States ``n`` of a system."""

MEMORY_FRACTION = 0.75
"""The share of the available memory one solve may be estimated to use."""

BYTES_PER_NUMBER = 8
_TABLES, _FUSED, _SQUARE = 40, 16, 2
_ALWAYS_FITS = 256 * 1024**2  # below this the available memory is not even read


def check_tracking_steps(steps: int, laps: int = 1, name: str = "steps") -> int:
    """Refuse more than :data:`MAX_TRACKING_STEPS` tracking steps over ``laps`` laps."""
    if steps * max(laps, 1) > MAX_TRACKING_STEPS:
        raise InputError(
            name,
            f"at most {MAX_TRACKING_STEPS} tracking steps over all laps (each is one integration "
            "of the state equations and keeps a configuration)",
            f"{steps} x {laps} laps",
        )
    return steps


def estimate_bytes(n: int, m: int, p: int, steps: int, batch: int = 1) -> int:
    """Estimated peak memory of one solve, in bytes (see the module docstring)."""
    tables = _TABLES * steps * (m * p + n + m)
    fused = _FUSED * max(batch, 1) * (1 + p) * n
    square = _SQUARE * p * p
    return BYTES_PER_NUMBER * (tables + fused + square)


def available_bytes() -> int | None:
    """Memory this process may still use, in bytes, or ``None`` when it cannot be told."""
    limit = os.environ.get("ENDOIK_MEMORY_LIMIT", "").strip()
    if limit:
        return _parse_bytes(limit)
    candidates = [_meminfo_available(), _cgroup_room()]
    found = [c for c in candidates if c is not None]
    return min(found) if found else None


def check_problem(
    n: int,
    m: int,
    p: int,
    steps: int | None,
    batch: int = 1,
    *,
    names: dict[str, str] | None = None,
) -> None:
    """Raise :class:`~endoik.common.errors.InputError` when a solve of these sizes cannot run.

    Parameters
    ----------
    n, m, p : int
        States, inputs and coefficients.
    steps : int or None
        RK4 steps (``None`` for an adaptive integrator: its tables are not sized by steps).
    batch : int
        Number of problems solved together.
    names : dict
        The argument to name for ``"system"``, ``"basis"`` and ``"steps"``
        (the command line passes ``--system``, ``--basis``, ``--steps``).
    """
    names = {"system": "system", "basis": "basis", "steps": "steps", **(names or {})}
    _check_caps(n, p, steps, names)
    _check_memory(n, m, p, steps, batch, names)


def _check_caps(n: int, p: int, steps: int | None, names: dict[str, str]) -> None:
    """Refuse more than :data:`MAX_STATES` states, :data:`MAX_COEFFICIENTS` coefficients or
    :data:`MAX_STEPS` steps."""
    if n > MAX_STATES:
        raise InputError(
            names["system"],
            f"a system with at most {MAX_STATES} states (the fused state of the solver has "
            "(1 + p) × n entries and p grows with n)",
            f"{n} states",
        )
    if p > MAX_COEFFICIENTS:
        raise InputError(
            names["basis"],
            f"at most {MAX_COEFFICIENTS} coefficients (each RK4 stage carries the "
            "sensitivity to every coefficient, and the metric is p × p)",
            f"{p} coefficients",
        )
    if steps is not None:
        check_steps(steps, names["steps"])


def check_steps(steps: int, name: str = "steps") -> int:
    """Refuse more than :data:`MAX_STEPS` steps of a fixed-step integrator."""
    if steps > MAX_STEPS:
        raise InputError(
            name,
            f"at most {MAX_STEPS} RK4 steps (the verification integrates twice as many, "
            "and the basis is tabulated on every step)",
            brief(steps),
        )
    return steps


def _check_memory(n: int, m: int, p: int, steps: int | None, batch: int, names: dict) -> None:
    """Refuse a solve estimated to need more than :data:`MEMORY_FRACTION` of the available
    memory, naming the argument that contributes most."""
    need = estimate_bytes(n, m, p, steps or 0, batch)
    if need <= _ALWAYS_FITS:
        return
    have = available_bytes()
    if have is None or need <= MEMORY_FRACTION * have:
        return
    k = steps or 0
    raise InputError(
        names[_largest_part(n, m, p, k, batch)],
        f"a problem whose solve fits in memory: about {_human(need)} estimated "
        f"(n = {n} states, p = {p} coefficients, {k} RK4 steps, batch {batch}) "
        f"against {_human(have)} available",
        None,
    )


def _largest_part(n: int, m: int, p: int, steps: int, batch: int) -> str:
    """Which size to blame for too much memory: ``steps``, ``basis`` or ``system``."""
    parts = {
        "steps": _TABLES * steps * (m * p + n + m),
        "basis": _SQUARE * p * p + _FUSED * batch * (1 + p) * n,
    }
    culprit = max(parts, key=parts.get)
    if culprit == "basis" and n > p:
        culprit = "system"
    return culprit


def _human(nbytes: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB"):
        if nbytes < 1024 or unit == "TiB":
            return f"{nbytes:.0f} {unit}" if unit == "bytes" else f"{nbytes:.1f} {unit}"
        nbytes /= 1024
    return f"{nbytes:.1f} TiB"  # pragma: no cover


def _parse_bytes(text: str) -> int:
    scale = {"K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}
    body = text.upper().removesuffix("B").removesuffix("I")
    factor = scale.get(body[-1:], 1)
    if body[-1:] in scale:
        body = body[:-1]
    try:
        value = float(body) * factor
    except ValueError:
        raise InputError(
            "ENDOIK_MEMORY_LIMIT", "a number of bytes (suffix K, M, G or T allowed)", repr(text)
        ) from None
    if not value > 0:
        raise InputError("ENDOIK_MEMORY_LIMIT", "a positive number of bytes", repr(text))
    return int(value)


def _meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import psutil

        return int(psutil.virtual_memory().available)
    except Exception:  # psutil is optional
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _cgroup_room() -> int | None:
    """Room left under a cgroup v2 (or v1) memory limit, if one is set."""
    pairs = (
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "/sys/fs/cgroup/memory/memory.usage_in_bytes",
        ),
    )
    for limit_file, usage_file in pairs:
        try:
            limit = Path(limit_file).read_text().strip()
            if limit == "max" or int(limit) >= 1 << 60:
                return None
            return max(int(limit) - int(Path(usage_file).read_text().strip()), 0)
        except (OSError, ValueError):
            continue
    return None
