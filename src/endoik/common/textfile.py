"""Text files named by the user (scenes, TPCAP cases), read with bounded size."""

from __future__ import annotations

from pathlib import Path

from .errors import InputError

MAX_FILE_BYTES = 50_000_000
"""Largest scene or case file read (bytes)."""


def read_text(path, argument: str) -> str:
    """The UTF-8 text of a file named by ``argument``; an :class:`InputError` that names
    the file when it cannot be read, is too large or is not UTF-8."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise InputError(argument, f"a file of at most {MAX_FILE_BYTES:,} bytes", str(path))
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(argument, "a file that can be read", f"{path}: {exc.strerror}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            argument, "a UTF-8 text file", f"{path}: byte {exc.start} is not UTF-8"
        ) from None
