"""Helpers shared by the command modules."""

from __future__ import annotations

import contextlib
import sys


def print_json(obj) -> None:
    """One JSON document on stdout (NumPy values plain, NaN and inf as ``null``)."""
    from ..common.jsonio import dumps

    sys.stdout.write(dumps(obj) + "\n")


@contextlib.contextmanager
def progress_bar(show: bool, total: int | None, description: str, *, transient: bool = True):
    """A progress bar on stderr for a long command; yields ``advance``.

    ``advance(text=None, steps=1, total=None)`` moves the bar by ``steps``,
    optionally renaming it and changing its total.  With ``show`` false (or
    stderr not a terminal, when ``show`` is ``"tty"``), ``advance`` does nothing.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    if not show or (show == "tty" and not console.is_terminal):
        yield lambda *args, **kwargs: None
        return
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    with Progress(*columns, TimeElapsedColumn(), console=console, transient=transient) as bar:
        task = bar.add_task(description, total=total)

        def advance(text: str | None = None, steps: int = 1, total: int | None = None):
            changes = {} if text is None else {"description": text}
            if total is not None:
                changes["total"] = total
            bar.update(task, advance=steps, **changes)

        yield advance
