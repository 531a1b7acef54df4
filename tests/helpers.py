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
