"""Helpers shared by the test modules (pytest puts this folder on the import path)."""

from __future__ import annotations

from endoik.cli import main


def run_cli(argv, capsys):
    """Run the CLI in-process; return (exit code, stdout, stderr)."""
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


CTRL_C_AT_ITS_DEFAULT = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"
"""Code a child runs first, to see Ctrl-C as a terminal's foreground job does.

A shell that runs the tests as a background job ignores SIGINT, and its
children inherit that (Python then installs no KeyboardInterrupt handler).
Resetting it in the child's own code, not in a ``preexec_fn``, keeps the
fork-free process start (a fork of this multithreaded process can deadlock).
"""
