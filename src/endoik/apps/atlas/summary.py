"""The numbers of an atlas: how much converged, how many iterations it took."""

from __future__ import annotations

import numpy as np

from ...solving.status import Status
from .store import NOT_COMPUTED, open_atlas


def iteration_statistics(iterations: np.ndarray) -> dict:
    """Mean, median, 90th percentile, minimum and maximum of the iteration counts given."""
    it = np.asarray(iterations).ravel()
    if it.size == 0:
        return dict(count=0, mean=None, median=None, p90=None, min=None, max=None)
    return dict(
        count=int(it.size),
        mean=float(np.mean(it)),
        median=float(np.median(it)),
        p90=float(np.percentile(it, 90)),
        min=int(np.min(it)),
        max=int(np.max(it)),
    )


def summarize(path) -> dict:
    """Converged fraction, status counts and iteration statistics of the atlas at ``path``.

    Iteration statistics are over the converged points.  The keys ``points``
    and ``converged_fraction`` cover all settings; ``settings`` has one entry
    per setting.
    """
    ds = open_atlas(path)
    status = np.asarray(ds["status"].values)
    iterations = np.asarray(ds["iterations"].values)
    per_setting = []
    for i in range(status.shape[0]):
        s, it = status[i], iterations[i]
        entry = dict(
            setting=i,
            inverse=str(ds["inverse"].values[i]),
            gamma=float(ds["gamma"].values[i]),
            eps=float(ds["eps"].values[i]),
            basis=str(ds["basis"].values[i]),
            step=str(ds["step"].values[i]),
        )
        entry.update(_counts(s, it))
        per_setting.append(entry)
    out = _counts(status, iterations)
    out["settings"] = per_setting
    return out


def _counts(status: np.ndarray, iterations: np.ndarray) -> dict:
    done = status != NOT_COMPUTED
    converged = status == Status.CONVERGED
    n_done = int(np.sum(done))
    return dict(
        points=int(status.size),
        points_computed=n_done,
        converged_fraction=float(np.sum(converged) / n_done) if n_done else 0.0,
        statuses={v.label: int(np.sum(status == v)) for v in Status if v is not Status.RUNNING},
        iterations=iteration_statistics(iterations[converged]),
    )
