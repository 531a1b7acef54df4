"""Output files written whole: to a temporary file beside the target, renamed when complete.

A failure or Ctrl-C while a picture or an animation is written leaves the target as
it was (absent, or the previous file) and no temporary file: :func:`discard_partial`
removes the ones still open, and the command line calls it before it exits on Ctrl-C.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
from pathlib import Path

from .errors import InputError

_OPEN: set[Path] = set()
_LOCK = threading.Lock()


def check_writable(path, argument: str) -> Path:
    """``path`` as a :class:`~pathlib.Path` if a file can be written there, else an
    :class:`InputError` naming ``argument`` (checked before any work is done)."""
    path = Path(path).expanduser()
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(argument, "a file in an existing directory", str(path))
    if path.is_dir():
        raise InputError(argument, "a file name, not a directory", str(path))
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise InputError(argument, "a file that can be written", str(path))
    return path


@contextlib.contextmanager
def written_whole(path):
    """Yield a temporary path beside ``path`` (same suffix); on success it replaces
    ``path`` in one rename, on any exception (Ctrl-C included) it is deleted."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    with _LOCK:
        _OPEN.add(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        with _LOCK:
            _OPEN.discard(tmp)
        tmp.unlink(missing_ok=True)


def save_figure(fig, path, dpi: int) -> None:
    """``fig.savefig`` into ``path``, written whole (:func:`written_whole`)."""
    with written_whole(path) as tmp:
        fig.savefig(tmp, dpi=dpi)


def write_text(path, text: str) -> None:
    """``text`` into ``path``, written whole (:func:`written_whole`)."""
    with written_whole(path) as tmp:
        tmp.write_text(text)


def discard_partial() -> None:
    """Delete the temporary files of every output still being written."""
    with _LOCK:
        for tmp in list(_OPEN):
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
        _OPEN.clear()
