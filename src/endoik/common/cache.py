"""The on-disk cache of compiled XLA programs, shared by repeated runs (no JAX import)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

_SETTINGS = (
    ("jax_persistent_cache_min_compile_time_secs", 0.0),
    ("jax_persistent_cache_min_entry_size_bytes", 0),
)


def setup_compilation_cache() -> None:
    """Let repeated command-line runs reuse compiled XLA programs.

    The cache lives in ``$ENDOIK_CACHE_DIR`` (default: ``endoik/jax`` in the user's
    cache folder, ``$XDG_CACHE_HOME`` or ``~/.cache``); ``ENDOIK_CACHE_DIR=off``
    disables it (the test suite and CI do).  Before JAX is imported the settings
    go into JAX's environment variables, so that a command that computes
    nothing (``--help``, a refused argument) never imports JAX.
    """
    where = os.environ.get("ENDOIK_CACHE_DIR", "").strip() or str(default_cache_dir())
    if where.lower() == "off":
        return
    try:
        Path(where).mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    settings = (("jax_compilation_cache_dir", where), *_SETTINGS)
    if "jax" in sys.modules:
        config = sys.modules["jax"].config
        for name, value in settings:
            config.update(name, value)
    else:
        for name, value in settings:
            os.environ[name.upper()] = str(value)


def default_cache_dir() -> Path:
    """``endoik/jax`` in the user's cache folder (``$XDG_CACHE_HOME``, else ``~/.cache``)."""
    base = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "endoik" / "jax"
