"""Cases of the TPCAP parking benchmark (IEEE IV 2022) as scenes.

A case file is one line of comma-separated numbers: the start pose
``x0, y0, θ0`` and the goal pose ``xf, yf, θf`` of the rear-axle midpoint, the
number of obstacles ``n``, the number of vertices of each, then each
obstacle's vertices ``x1, y1, x2, y2, …`` (simple polygons in either
orientation, some not convex).  The competition's vehicle and limits
(:data:`VEHICLE`, :data:`LIMITS`) and its planning area (the bounding box of
the start and goal positions widened by :data:`AREA_MARGIN` on every side;
the whole body stays inside) complete the scene.  The car starts and ends at
rest with its wheels straight, and the final time is free.

The competition's model drives the rear axle (``x' = v cos θ``,
``θ' = v tan φ / L``); endoik's car drives the front wheels
(``x' = v cos θ cos φ``, ``θ' = v sin φ / L``).  They trace the same paths
with ``v_rear = v cos φ``, so the competition's speed and acceleration limits
are bounds on ``rear_speed`` and ``rear_acceleration``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..common.errors import InputError
from ..common.textfile import read_text

VEHICLE = {"wheelbase": 2.8, "front_overhang": 0.96, "rear_overhang": 0.929, "width": 1.942}
"""The competition's vehicle (metres)."""

LIMITS = {"phi": 0.75, "w": 0.5, "rear_speed": 2.5, "rear_acceleration": 1.0}
"""The competition's limits: steering angle (rad), steering rate (rad/s), speed (m/s),
acceleration (m/s²), all symmetric."""

AREA_MARGIN = 8.0
"""The planning area's margin around the start and goal positions (metres)."""

MAX_OBSTACLES = 1000
MAX_VERTICES = 10_000


def read_tpcap(path) -> dict:
    """The scene table (the TOML vocabulary) of a TPCAP case file."""
    path = Path(path)
    text = read_text(path, "scene")
    try:
        V = [float(v) for v in text.replace("\n", ",").split(",") if v.strip()]
    except ValueError:
        raise InputError("scene", "comma-separated numbers (a TPCAP case)", str(path)) from None
    return tpcap_dict(V, path.stem)


def tpcap_dict(V, name: str = "tpcap") -> dict:
    """The scene table of a case given as its list of numbers ``V``."""
    V = np.asarray(V, dtype=float)
    if V.ndim != 1 or V.size < 7 or not np.all(np.isfinite(V)):
        raise InputError("scene", "a TPCAP case: at least 7 finite numbers", V.size)
    n = V[6]
    if n != int(n) or not 0 <= n <= MAX_OBSTACLES or V.size < 7 + n:
        raise InputError("scene", f"a TPCAP obstacle count within 0..{MAX_OBSTACLES}", n)
    n = int(n)
    counts = V[7 : 7 + n]
    if np.any(counts != np.round(counts)) or np.any(counts < 3) or counts.sum() > MAX_VERTICES:
        raise InputError("scene", f"TPCAP vertex counts >= 3 (at most {MAX_VERTICES} in all)")
    counts = counts.astype(int)
    if V.size != 7 + n + 2 * counts.sum():
        raise InputError("scene", f"{7 + n + 2 * counts.sum()} numbers in the TPCAP case", V.size)
    obstacles, k = [], 7 + n
    for i, c in enumerate(counts):
        pts = V[k : k + 2 * c].reshape(c, 2)
        obstacles.append({"type": "polygon", "name": f"obstacle {i + 1}", "points": pts.tolist()})
        k += 2 * c
    start, goal = V[0:3], V[3:6]
    lo = np.minimum(start[:2], goal[:2]) - AREA_MARGIN
    hi = np.maximum(start[:2], goal[:2]) + AREA_MARGIN
    area = [
        ((1.0, 0.0), lo[0], "area, west"),
        ((-1.0, 0.0), -hi[0], "area, east"),
        ((0.0, 1.0), lo[1], "area, south"),
        ((0.0, -1.0), -hi[1], "area, north"),
    ]
    for normal, offset, label in area:
        obstacles.append(
            {"type": "halfplane", "name": label, "normal": list(normal), "offset": float(offset)}
        )
    L = VEHICLE["wheelbase"]
    bounds = {k: [-v, v] for k, v in LIMITS.items()}
    return {
        "name": name,
        "description": "TPCAP parking case (IEEE IV 2022), the competition's vehicle and limits.",
        "system": "car",
        "start": [*map(float, start), 0.0],
        "goal": [*map(float, goal), 0.0],
        "rest": True,
        "parameters": {"wheelbase": L},
        "footprint": {
            "length": VEHICLE["front_overhang"] + L + VEHICLE["rear_overhang"],
            "width": VEHICLE["width"],
            "rear_overhang": VEHICLE["rear_overhang"],
        },
        "bounds": bounds,
        "obstacles": obstacles,
    }
