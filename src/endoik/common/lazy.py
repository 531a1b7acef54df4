"""Packages whose public names are imported on first use (PEP 562).

A command that only prints its help or refuses an argument then never pays for
JAX, NumPy or Dask.
"""

from __future__ import annotations

import importlib


def lazy_names(package: str, homes: dict[str, str], public: list[str]):
    """``(__getattr__, __dir__)`` for ``package``: ``homes`` maps each name to the module
    (relative to the package) it is imported from, on first use."""

    def __getattr__(name: str):
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(home, package), name)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__():
        return sorted(public)

    return __getattr__, __dir__
