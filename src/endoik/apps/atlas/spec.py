"""What an atlas sweeps: a grid of initial states (or of targets), a list of settings, and its
tiling into tasks.

An atlas solves the same inverse kinematics problem from every initial state of
a square grid in a plane of the state space, for each of a list of solver
settings.  When its two axes name task-space coordinates instead (a mobile
manipulator's ``ee_x, ee_y``), the grid is one of targets ``y_d`` around the target,
every run starting from the one initial state ``center``.  The default is the paper's
plane: ``q0 = (x, 0, 0, y)`` with ``(x, y)`` on an ``N × N`` grid over ``[−L, L]²``
around the target, in which the paper's points A–H lie on the circle of radius 10.

Everything here is plain data with a JSON form, stored in the atlas so that a
re-run can check that it continues the same sweep.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ...common.errors import InputError
from ...common.validate import as_vector, integer_at_least, positive

ATLAS_FORMAT = 1
"""Version of the store layout, kept in the store's attributes."""


@dataclass(frozen=True)
class Grid:
    """A square grid of initial states in the plane of two state components.

    Parameters
    ----------
    axes : (str, str)
        Names of the state components (or of the task-space coordinates) varied along x
        (columns) and y (rows).
    resolution : int
        ``N``: the grid has ``N × N`` points (odd ``N`` puts a column on x = centre).
    extent : float
        ``L``: each varied component covers ``centre ± L``.
    center : tuple of float
        The full initial state at the middle of the grid; the components not
        varied keep these values.
    """

    axes: tuple[str, str]
    resolution: int
    extent: float
    center: tuple[float, ...]

    def __post_init__(self):
        integer_at_least(self.resolution, "resolution", 1)
        positive(self.extent, "extent")
        if len(self.axes) != 2 or self.axes[0] == self.axes[1]:
            raise InputError("axes", "two different state names", ",".join(self.axes))

    def values(self, center: float) -> np.ndarray:
        """The ``N`` grid values of one axis around ``center``."""
        return np.linspace(-self.extent, self.extent, self.resolution) + center


@dataclass(frozen=True)
class Settings:
    """One setting of the solver, fully resolved (no defaults left to look up).

    Parameters
    ----------
    inverse : str
        ``extended`` (the closed form F E⁻¹ of eq. 26), ``pseudo`` or ``damped``
        (:data:`endoik.robots.registry.INVERSES`).
    gamma : float
        Decay rate γ of eq. (9): the Euler step length.
    eps : float
        ε of the augmenting map (19) for ``extended``; ``δ² = ε`` for ``damped``.
    lam0 : tuple of float
        Initial configuration λ0 in the order of the basis labels.
    basis : str
        ``fourier:h1,h2,…`` or ``legendre:d1,d2,…``.
    step : str
        ``fixed`` (the Euler step γ) or ``adaptive``
        (:class:`~endoik.solving.stepping.AdaptiveStep`).
    """

    inverse: str
    gamma: float
    eps: float
    lam0: tuple[float, ...]
    basis: str
    step: str = "fixed"

    def label(self) -> str:
        """A short human-readable description, for picture titles."""
        text = self.inverse
        if self.inverse in ("extended", "damped"):
            text += f", ε={self.eps:g}"
        text += f", γ={self.gamma:g}" if self.step == "fixed" else f", {self.step} step"
        return f"{text}, {self.basis}"


@dataclass(frozen=True)
class AtlasSpec:
    """A whole sweep: system, grid, settings, solver limits and the task size.

    Parameters
    ----------
    system : str
        Name of the control system (``chained`` is the paper's eq. (16)).
    state_names : tuple of str
        The system's state names (for the grid axes).
    output_names : tuple of str
        The system's task-space names: axes among them (and not among the states) make a
        grid of targets.
    target : tuple of float
        ``y_d``.
    grid : Grid
    settings : tuple of Settings
    steps : int
        RK4 steps on [0, T].
    tol : float
        Stop when ``‖e‖₂ < tol``.
    max_iter : int
        Iteration limit of each run.
    chunk : int
        Grid points per task (see :meth:`tile_shape`).
    integrator : str
        ``rk4`` (RK4 with ``steps`` steps) or ``exact`` (:class:`~endoik.model.exact.Exact`).
    """

    system: str
    state_names: tuple[str, ...]
    target: tuple[float, ...]
    grid: Grid
    settings: tuple[Settings, ...]
    steps: int = 100
    tol: float = 1e-6
    max_iter: int = 500
    chunk: int = 1024
    format: int = field(default=ATLAS_FORMAT)
    integrator: str = "rk4"
    output_names: tuple[str, ...] = ()

    def __post_init__(self):
        integer_at_least(self.steps, "steps", 1)
        positive(self.tol, "tol")
        integer_at_least(self.max_iter, "max_iter", 1)
        integer_at_least(self.chunk, "chunk", 1)
        if self.integrator not in ("rk4", "exact"):
            raise InputError("integrator", "rk4 or exact", repr(self.integrator))
        if not self.settings:
            raise InputError("settings", "at least one setting")
        as_vector(self.grid.center, "center", len(self.state_names))
        targets = [n in self.output_names and n not in self.state_names for n in self.grid.axes]
        if any(targets) and not all(targets):
            raise InputError(
                "axes", "two state names, or two task-space names", ",".join(self.grid.axes)
            )
        for name in self.grid.axes:
            if name not in self.state_names and name not in self.output_names:
                raise InputError(
                    "axes",
                    f"state names among {', '.join(self.state_names)}"
                    + (f", or task-space names among {', '.join(self.output_names)}"
                       if set(self.output_names) - set(self.state_names) else ""),
                    name,
                )  # fmt: skip

    # -- the grid --------------------------------------------------------------------
    @property
    def over_targets(self) -> bool:
        """Whether the grid varies the target (its axes are task-space names)."""
        return self.grid.axes[0] not in self.state_names

    @property
    def axis_index(self) -> tuple[int, int]:
        """Indices in the state vector (or in the target, :attr:`over_targets`) of the
        components varied along x and y."""
        names = self.output_names if self.over_targets else self.state_names
        return tuple(names.index(name) for name in self.grid.axes)

    def axis_values(self, axis: int) -> np.ndarray:
        """Grid values along x (``axis=0``, columns) or y (``axis=1``, rows)."""
        middle = self.target if self.over_targets else self.grid.center
        return self.grid.values(middle[self.axis_index[axis]])

    def _plane(self, middle, rows: slice, cols: slice) -> np.ndarray:
        x, y = self.axis_values(0)[cols], self.axis_values(1)[rows]
        v = np.empty((y.size, x.size, len(middle)))
        v[...] = np.asarray(middle, dtype=float)
        ix, iy = self.axis_index
        v[:, :, ix] = x[None, :]
        v[:, :, iy] = y[:, None]
        return v

    def states(self, rows: slice, cols: slice) -> np.ndarray:
        """Initial states of the block ``rows × cols`` of the grid, shape ``(r, c, n)``
        (``center`` at every point of a grid of targets)."""
        if self.over_targets:
            x, y = self.axis_values(0)[cols], self.axis_values(1)[rows]
            return np.broadcast_to(
                np.asarray(self.grid.center, dtype=float), (y.size, x.size, len(self.grid.center))
            ).copy()
        return self._plane(self.grid.center, rows, cols)

    def targets(self, rows: slice, cols: slice) -> np.ndarray:
        """Targets of the block ``rows × cols``, shape ``(r, c, m)`` (``target`` at every
        point of a grid of initial states)."""
        if self.over_targets:
            return self._plane(self.target, rows, cols)
        x, y = self.axis_values(0)[cols], self.axis_values(1)[rows]
        return np.broadcast_to(
            np.asarray(self.target, dtype=float), (y.size, x.size, len(self.target))
        ).copy()

    # -- tasks ---------------------------------------------------------------------
    @property
    def tile_shape(self) -> tuple[int, int]:
        """Rows × columns of grid points in one task.

        Whole grid rows when ``chunk ≥ N`` (``chunk // N`` of them), otherwise
        ``chunk`` points of one row.  Every task solves a batch of exactly this
        many points (the last ones padded), so each worker compiles once.
        """
        n = self.grid.resolution
        if self.chunk >= n:
            return min(n, self.chunk // n), n
        return 1, self.chunk

    @property
    def tiles_per_setting(self) -> tuple[int, int]:
        """Number of tile rows and tile columns."""
        n = self.grid.resolution
        tr, tc = self.tile_shape
        return math.ceil(n / tr), math.ceil(n / tc)

    @property
    def n_tasks(self) -> int:
        rows, cols = self.tiles_per_setting
        return len(self.settings) * rows * cols

    def tasks(self) -> list[tuple[int, int, int]]:
        """Every task as ``(setting, tile_row, tile_col)``, in sweep order."""
        rows, cols = self.tiles_per_setting
        return [
            (s, r, c) for s in range(len(self.settings)) for r in range(rows) for c in range(cols)
        ]

    def tile_slices(self, tile_row: int, tile_col: int) -> tuple[slice, slice]:
        """Grid rows (y) and columns (x) of one tile (the edge tiles may be smaller)."""
        n = self.grid.resolution
        tr, tc = self.tile_shape
        return (
            slice(tile_row * tr, min(n, (tile_row + 1) * tr)),
            slice(tile_col * tc, min(n, (tile_col + 1) * tc)),
        )

    @property
    def points(self) -> int:
        """Solves in the whole sweep: settings × N²."""
        return len(self.settings) * self.grid.resolution**2

    # -- JSON ------------------------------------------------------------------------
    def to_json(self) -> str:
        data = asdict(self)
        if data["integrator"] == "rk4":  # specs stored before the choice existed stay equal
            del data["integrator"]
        if not data["output_names"]:
            del data["output_names"]  # likewise: a grid of states names none
        return json.dumps(data, sort_keys=True, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> AtlasSpec:
        data = json.loads(text)
        grid = data.pop("grid")
        grid["axes"] = tuple(grid["axes"])
        grid["center"] = tuple(grid["center"])
        settings = []
        for s in data.pop("settings"):
            s["lam0"] = tuple(s["lam0"])
            settings.append(Settings(**s))
        data["state_names"] = tuple(data["state_names"])
        data["output_names"] = tuple(data.get("output_names", ()))
        data["target"] = tuple(data["target"])
        return cls(grid=Grid(**grid), settings=tuple(settings), **data)

    def differences(self, other: AtlasSpec) -> list[str]:
        """Names of the top-level fields in which two sweeps differ."""
        a, b = json.loads(self.to_json()), json.loads(other.to_json())
        return sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
