"""The ``endoik`` command line.

Each sub-command lives in its own module with a ``register(app)`` function.
:func:`main` turns every :class:`~endoik.errors.InputError` and usage error
into one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import sys

import typer

from .. import __version__

COMMAND_MODULES = ("paper", "solve", "reproduce", "compare", "track", "atlas", "plan")


def _version(value: bool):
    if value:
        typer.echo(f"endoik {__version__}")
        raise typer.Exit()


def build_app() -> typer.Typer:
    import importlib

    app = typer.Typer(
        name="endoik",
        help="Jacobian inverse kinematics of mobile robots in the endogenous configuration space.",
        no_args_is_help=True,
        pretty_exceptions_enable=False,
        add_completion=False,
    )

    @app.callback()
    def _root(
        version: bool = typer.Option(
            False, "--version", callback=_version, is_eager=True, help="Print the version."
        ),
    ):
        """Jacobian inverse kinematics of mobile robots in the endogenous configuration space."""

    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(app)
    return app


def fail(message: str, code: int = 2) -> None:
    """Print one line on stderr and exit (bad input: 2)."""
    text = " ".join(str(message).split())
    print(f"endoik: error: {text}", file=sys.stderr)
    raise SystemExit(code)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``endoik`` console script."""
    from ..errors import EndoikError
    from .common import setup_compilation_cache

    setup_compilation_cache()
    app = build_app()
    try:
        result = app(args=argv, standalone_mode=False, prog_name="endoik")
    except typer.Exit as exc:
        result = exc.exit_code
    except typer.Abort:
        fail("aborted", 130)
    except typer.TyperException as exc:  # usage errors, bad parameters
        message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        param = getattr(exc, "param", None)
        hint = getattr(param, "opts", None) or []
        if hint and hint[0] not in message:
            message = f"{hint[0]}: {message}"
        fail(message, getattr(exc, "exit_code", 2) or 2)
    except EndoikError as exc:
        fail(str(exc), 2)
    except (OSError, ValueError) as exc:
        fail(f"{type(exc).__name__}: {exc}", 2)
    code = result if isinstance(result, int) else 0
    if argv is None:
        sys.exit(code)
    return code
