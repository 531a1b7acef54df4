"""The atlas on disk: a zarr store that xarray opens, written one finished task at a time.

Layout (``xarray.open_zarr(path)`` shows it)::

    dims    setting, <y axis> (rows), <x axis> (columns), coefficient, tile_row, tile_col
    coords  the grid values of both axes; per setting its inverse, γ, ε, basis,
            step, measure name, λ0 and coefficient labels
    data    status, iterations, function_evaluations, error, verified_error,
            min_measure, min_rcond (setting, y, x); lam (setting, y, x, coefficient);
            completed (setting, tile_row, tile_col)

One zarr chunk of every data variable is exactly one task's tile, so a task
is written without reading or touching any other.  Only the client writes.
It writes the data of a tile first and its ``completed`` flag last; zarr
writes each chunk through a temporary file and a rename, so a process killed
at any moment leaves every chunk either old or new, and a tile counts as done
only once its flag is on disk.  A re-run computes the tiles without a flag and
overwrites whatever partial data they hold.  Unfinished points read as status
``-1`` and NaN.  (This protects against the process being killed; surviving a
power cut would also need the operating system to flush its caches.)

Every chunk carries a CRC-32C checksum (zstd, then the ``crc32c`` codec).
:meth:`AtlasStore.recover`, which a resumed sweep runs first, reads every
finished tile back: a chunk that fails its checksum or does not decode, a
finished tile whose statuses read as not computed (a chunk file gone), or an
unreadable ``completed`` flag marks the tile as damaged.  It is reported by
name with a :class:`DamagedTileWarning` and computed again, never read as data.
"""

from __future__ import annotations

import os
import shutil
import uuid
import warnings
from pathlib import Path

import numpy as np

from ...common.errors import InputError
from ...solving.status import Status
from .build import measure_name
from .compute import QUANTITIES
from .spec import AtlasSpec

NOT_COMPUTED = -1
"""Status of a point whose tile is not finished."""

_WRITE_ORDER = ("lam",) + tuple(q for q in QUANTITIES if q != "status") + ("status",)

_DESCRIPTIONS = dict(
    status="how the run ended (see flag_meanings; -1: not computed yet)",
    iterations="accepted steps of eq. (10)",
    function_evaluations="end-point evaluations (with Jacobian or, for trial steps, without)",
    error="final task-space error ‖K(λ) − y_d‖₂",
    verified_error="final error with the end point recomputed by the refined integrator",
    integration_error="‖K(λ) − K_refined(λ)‖, the integration error of the final stage",
    refinements="how often the integration refined itself (twice the RK4 steps each time)",
    min_measure="smallest |measure| along the run; the measure is the coordinate measure_name",
    min_rcond="smallest reciprocal condition number of the inverted matrix along the run",
    lam="final configuration λ (coefficients in the order of coefficient_label)",
    completed="1 once the task's tile is written in full",
)


class DamagedTileWarning(UserWarning):
    """A finished tile of an atlas store could not be read back; it is computed again."""


_SLAB_BYTES = 64 * 2**20
"""Bytes read at once when checking the finished tiles."""


def _codecs() -> dict:
    """zstd (as zarr's default), then a CRC-32C checksum of each stored chunk."""
    from zarr.codecs import Crc32cCodec, ZstdCodec

    return {"compressors": (ZstdCodec(level=0), Crc32cCodec())}


class AtlasStore:
    """An atlas store on disk for one sweep (create it with :meth:`open`)."""

    def __init__(self, path: Path, spec: AtlasSpec):
        import zarr

        self.path = Path(path)
        self.spec = spec
        self._group = zarr.open_group(str(self.path), mode="r+")
        # Open every array once: looking one up in the group reads its metadata.
        self._arrays = {name: self._group[name] for name in _WRITE_ORDER + ("completed",)}

    # -- opening ---------------------------------------------------------------------
    @classmethod
    def open(cls, path, spec: AtlasSpec) -> AtlasStore:
        """Open the store of ``spec`` at ``path``, creating it if absent.

        Raises :class:`~endoik.common.errors.InputError` if ``path`` holds something
        else, or an atlas of a different sweep.
        """
        path = Path(path)
        if not path.exists():
            _create(path, spec)
        found = read_spec(path)
        if found.to_json() != spec.to_json():
            raise InputError(
                "out",
                "a new path, or the store of the same sweep to resume it",
                f"a store made with different {', '.join(spec.differences(found))}",
            )
        return cls(path, spec)

    # -- progress --------------------------------------------------------------------
    def completed(self) -> np.ndarray:
        """``(settings, tile_rows, tile_cols)`` booleans: which tasks are finished.

        A flag that cannot be read counts as not finished (see :meth:`recover`).
        """
        return self._flags()[0]

    def _flags(self) -> tuple[np.ndarray, dict]:
        """The finished flags, and ``{task: reason}`` for the flags that cannot be read."""
        flags = self._arrays["completed"]
        try:
            return np.asarray(flags[...]) == 1, {}
        except Exception:  # a damaged flag chunk: read the flags one by one
            pass
        done = np.zeros(flags.shape, dtype=bool)
        unreadable = {}
        for task in self.spec.tasks():
            try:
                done[task] = int(flags[task]) == 1
            except Exception as exc:
                unreadable[task] = f"completed: {_reason(exc)}"
        return done, unreadable

    def recover(self) -> list[tuple[tuple[int, int, int], str]]:
        """Find the damaged finished tiles, warn about each and mark it unfinished.

        Reads every finished tile of every variable back.  A tile is damaged
        when one of its chunks fails its checksum or does not decode, when
        its statuses read as not computed although its flag says finished
        (a chunk file is gone), or when its flag cannot be read.  Each is
        named in a :class:`DamagedTileWarning`, and its flag is cleared so
        that :meth:`missing` lists it again.

        Returns
        -------
        list of (task, reason)
            The damaged tiles, in sweep order.
        """
        done, damaged = self._flags()
        for name in _WRITE_ORDER:
            for task, reason in self._check(name, done).items():
                damaged.setdefault(task, reason)
        found = [(t, damaged[t]) for t in self.spec.tasks() if t in damaged]
        for task, reason in found:
            s, r, c = task
            warnings.warn(
                f"atlas tile (setting {s}, tile row {r}, tile column {c}) of {self.path} "
                f"is damaged ({reason}); computing it again",
                DamagedTileWarning,
                stacklevel=2,
            )
            self._arrays["completed"][s, r, c] = 0
        return found

    def _check(self, name: str, done: np.ndarray) -> dict:
        """``{task: reason}`` for the finished tiles whose ``name`` chunk is unreadable."""
        array = self._arrays[name]
        tr, tc = self.spec.tile_shape
        n_rows, n_cols = self.spec.tiles_per_setting
        row_bytes = tr * array.shape[2] * int(np.prod(array.shape[3:])) * array.dtype.itemsize
        step = max(1, _SLAB_BYTES // max(row_bytes, 1))
        bad = {}
        for s in range(done.shape[0]):
            for r0 in range(0, n_rows, step):
                r1 = min(r0 + step, n_rows)
                if not done[s, r0:r1].any():
                    continue
                try:
                    slab = np.asarray(array[s, r0 * tr : r1 * tr])
                except Exception:  # find the tiles: one by one
                    slab = None
                for r in range(r0, r1):
                    for c in range(n_cols):
                        if not done[s, r, c]:
                            continue
                        rows, cols = self.spec.tile_slices(r, c)
                        try:
                            if slab is None:
                                tile = np.asarray(array[s, rows, cols])
                            else:
                                tile = slab[rows.start - r0 * tr : rows.stop - r0 * tr, cols]
                        except Exception as exc:
                            bad[(s, r, c)] = f"{name}: {_reason(exc)}"
                            continue
                        if name == "status" and np.any(tile == NOT_COMPUTED):
                            bad[(s, r, c)] = "status: points not computed in a finished tile"
        return bad

    def missing(self) -> list[tuple[int, int, int]]:
        """Tasks still to compute, in sweep order."""
        done = self.completed()
        return [t for t in self.spec.tasks() if not done[t]]

    # -- writing ---------------------------------------------------------------------
    def write(self, task: tuple[int, int, int], result: dict) -> None:
        """Write one finished task: its data first, its ``completed`` flag last."""
        s, tile_row, tile_col = task
        rows, cols = self.spec.tile_slices(tile_row, tile_col)
        for name in _WRITE_ORDER:
            value = result[name]
            if name == "lam":
                p = value.shape[-1]
                full = np.full(value.shape[:2] + (self._arrays["lam"].shape[-1],), np.nan)
                full[..., :p] = value
                value = full
            self._arrays[name][s, rows, cols] = value
        self._arrays["completed"][s, tile_row, tile_col] = 1


def _reason(exc: BaseException) -> str:
    """Why a chunk could not be read, in a few words."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if "checksum" in text.lower():
        return "its chunk fails its CRC-32C checksum"
    text = text if len(text) <= 100 else text[:97] + "..."
    return f"its chunk does not decode: {text}"


def read_spec(path) -> AtlasSpec:
    """The sweep an atlas store holds (``InputError`` if ``path`` is not an atlas)."""
    import zarr

    path = Path(path)
    try:
        attrs = zarr.open_group(str(path), mode="r").attrs.asdict()
        text = attrs["endoik_atlas"]
    except Exception:
        raise InputError("out", "a new path or an endoik atlas store", str(path)) from None
    return AtlasSpec.from_json(text)


def open_atlas(path):
    """The atlas at ``path`` as an :class:`xarray.Dataset` (lazy, dask-backed)."""
    import xarray as xr

    read_spec(path)
    return xr.open_zarr(str(path))


def _create(path: Path, spec: AtlasSpec) -> None:
    """Write the empty store into a temporary directory, then rename it into place."""
    from .build import basis_from_spec

    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{uuid.uuid4().hex}.partial")
    bases = [basis_from_spec(s.basis) for s in spec.settings]
    dataset, encoding = _empty_dataset(spec, bases)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # zarr warns that consolidated metadata is an extension
            dataset.to_zarr(
                str(temporary), mode="w-", compute=False, encoding=encoding, consolidated=True
            )
        os.rename(temporary, path)
    except OSError as exc:
        shutil.rmtree(temporary, ignore_errors=True)
        if path.exists():  # another run created it first
            return
        raise InputError("out", "a writable path", f"{path} ({exc})") from None
    finally:
        shutil.rmtree(temporary, ignore_errors=True)


def _empty_dataset(spec: AtlasSpec, bases) -> tuple:
    """The dataset of an atlas with no point computed, and the zarr encoding of its variables."""
    import xarray as xr

    data, encoding = _empty_variables(spec, max(b.size for b in bases))
    dataset = xr.Dataset(
        data,
        coords=_coordinates(spec, bases),
        attrs={
            "title": f"endoik convergence atlas of {spec.system}",
            "endoik_atlas": spec.to_json(),
            "endoik_atlas_format": spec.format,
        },
    )
    _describe(dataset)
    return dataset, encoding


_FILLS = {
    "status": (np.int8, NOT_COMPUTED),
    "iterations": (np.int32, -1),
    "function_evaluations": (np.int32, -1),
    "refinements": (np.int8, -1),
}
"""Type and fill value of the integer quantities (the others: float, NaN)."""


def _empty_variables(spec: AtlasSpec, p: int) -> tuple[dict, dict]:
    """The data variables, lazy and filled with their "not computed" value, and their encoding.

    Each variable is chunked by tiles; ``p`` is the largest number of coefficients.
    """
    import dask.array as da

    n = spec.grid.resolution
    n_set = len(spec.settings)
    tr, tc = spec.tile_shape
    tile_rows, tile_cols = spec.tiles_per_setting
    x_name, y_name = spec.grid.axes
    grid_dims = ("setting", y_name, x_name)

    def lazy(shape, chunks, dtype, fill):
        return da.full(shape, fill, dtype=dtype, chunks=chunks)

    data, encoding = {}, {}
    for name in QUANTITIES:
        dtype, fill = _FILLS.get(name, (np.float64, np.nan))
        data[name] = (grid_dims, lazy((n_set, n, n), (1, tr, tc), dtype, fill))
        encoding[name] = {"fill_value": fill, **_codecs()}
    data["lam"] = (
        grid_dims + ("coefficient",),
        lazy((n_set, n, n, p), (1, tr, tc, p), float, np.nan),
    )
    encoding["lam"] = {"fill_value": np.nan, **_codecs()}
    data["completed"] = (
        ("setting", "tile_row", "tile_col"),
        lazy((n_set, tile_rows, tile_cols), (1, 1, 1), np.uint8, 0),
    )
    encoding["completed"] = {"fill_value": 0, **_codecs()}
    return data, encoding


def _coordinates(spec: AtlasSpec, bases) -> dict:
    """The grid values of both axes and, per setting, its settings, λ0 and coefficient labels."""
    n_set = len(spec.settings)
    p = max(b.size for b in bases)
    x_name, y_name = spec.grid.axes
    labels = np.full((n_set, p), "", dtype=object)
    lam0 = np.full((n_set, p), np.nan)
    for i, (s, b) in enumerate(zip(spec.settings, bases, strict=True)):
        labels[i, : b.size] = b.labels
        lam0[i, : b.size] = s.lam0

    def per_setting(values):
        return ("setting", np.array(values, dtype=object if isinstance(values[0], str) else None))

    return {
        "setting": np.arange(n_set),
        x_name: spec.axis_values(0),
        y_name: spec.axis_values(1),
        "coefficient": np.arange(p),
        "inverse": per_setting([s.inverse for s in spec.settings]),
        "gamma": per_setting([s.gamma for s in spec.settings]),
        "eps": per_setting([s.eps for s in spec.settings]),
        "basis": per_setting([s.basis for s in spec.settings]),
        "step": per_setting([s.step for s in spec.settings]),
        "measure_name": per_setting([measure_name(spec, i) for i in range(n_set)]),
        "lam0": (("setting", "coefficient"), lam0),
        "coefficient_label": (("setting", "coefficient"), labels),
    }


def _describe(dataset) -> None:
    """Attach the description of every variable and the meaning of the status codes."""
    for name, text in _DESCRIPTIONS.items():
        dataset[name].attrs["description"] = text
    dataset["status"].attrs["flag_values"] = [NOT_COMPUTED] + [
        int(v) for v in Status if v.label != "running"
    ]
    dataset["status"].attrs["flag_meanings"] = "not_computed " + " ".join(
        v.label for v in Status if v.label != "running"
    )
