"""Defaults of the atlas command (a leaf module: the command line reads them for its help)."""

DEFAULTS = dict(
    system="chained",
    resolution=129,
    extent=12.0,
    chunk=None,
    gamma=1.0,
    eps=1e-6,
    steps=100,
    tol=1e-6,
    max_iter=500,
)
"""Defaults of the atlas command: the paper's plane (A–H on the circle of radius 10 inside
the square), system and inverse, with γ = 1."""

TASKS_PER_WORKER = 4
"""Tasks per worker that the automatic chunk aims at: enough to balance the load and show
progress, few enough that each is a large vmapped batch."""

MAX_CHUNK = 65536
"""The largest task the automatic chunk makes (points): 16 rows of a 4096² grid."""
