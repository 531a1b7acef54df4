"""Convergence atlases: where, and for which settings, inverse kinematics converges.

An atlas solves the inverse kinematics problem from every initial state of a
grid (by default the paper's (q1, q4) plane around the target), for one or
more solver settings, and keeps per point the status, the iterations, the
final error, the smallest singularity measure along the run and the final λ.

* :mod:`~endoik.apps.atlas.spec` — the sweep as data (:class:`AtlasSpec`).
* :mod:`~endoik.apps.atlas.build` — names to endoik objects; :func:`make_spec`.
* :mod:`~endoik.apps.atlas.compute` — one task: a tile of points as one vmapped batch.
* :mod:`~endoik.apps.atlas.store` — the zarr store, resumable, safe to kill.
* :mod:`~endoik.apps.atlas.driver` — :func:`run_atlas` on a Dask cluster.
* :mod:`~endoik.apps.atlas.summary`, :mod:`~endoik.apps.atlas.pictures` — what it shows.

Example
-------
>>> from endoik.apps.atlas import make_spec, run_atlas, open_atlas   # doctest: +SKIP
>>> spec = make_spec(resolution=65, gammas=(0.2, 1.0))
>>> run_atlas(spec, "atlas.zarr")
>>> open_atlas("atlas.zarr").iterations.sel(setting=0, q1=5.0, q4=5.0)
"""

from typing import TYPE_CHECKING

from ...common.lazy import lazy_names

if TYPE_CHECKING:
    from .build import make_settings, make_spec
    from .driver import AtlasRun, run_atlas
    from .pictures import draw_pictures
    from .spec import AtlasSpec, Grid, Settings
    from .store import AtlasStore, open_atlas, read_spec
    from .summary import summarize

_HOMES = {
    "make_settings": ".build",
    "make_spec": ".build",
    "AtlasRun": ".driver",
    "run_atlas": ".driver",
    "draw_pictures": ".pictures",
    "AtlasSpec": ".spec",
    "Grid": ".spec",
    "Settings": ".spec",
    "AtlasStore": ".store",
    "open_atlas": ".store",
    "read_spec": ".store",
    "summarize": ".summary",
}

__all__ = [
    "AtlasRun",
    "AtlasSpec",
    "AtlasStore",
    "Grid",
    "Settings",
    "draw_pictures",
    "make_settings",
    "make_spec",
    "open_atlas",
    "read_spec",
    "run_atlas",
    "summarize",
]

__getattr__, __dir__ = lazy_names(__name__, _HOMES, __all__)
