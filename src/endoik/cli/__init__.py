"""The ``endoik`` command line.

Each sub-command lives in its own module with a ``register(app)`` function.
:func:`main` turns every :class:`~endoik.common.errors.InputError`, usage error and
file that cannot be read or written into one line on stderr and exit code 2, never a
traceback; any other exception (a defect of endoik) into one line that says so and
exit code 1 (``--debug`` prints the traceback); Ctrl-C into ``endoik: interrupted``
and exit code 130 within a fraction of a second.
"""

from __future__ import annotations

import os
import sys
import threading

import typer

from ..common.version import __version__

COMMAND_MODULES = ("paper", "solve", "systems", "reproduce", "compare", "track", "atlas", "plan")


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
        rich_markup_mode=None,  # plain help: no value placeholder on a flag, no rich import
    )

    @app.callback()
    def _root(
        version: bool = typer.Option(
            False, "--version", callback=_version, is_eager=True, help="Print the version."
        ),
        debug: bool = typer.Option(
            False, "--debug", help="Show the traceback of an internal error."
        ),
    ):
        """Jacobian inverse kinematics of mobile robots in the endogenous configuration space."""
        _DEBUG["on"] = debug

    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(app)
    return app


def fail(message: str, code: int = 2) -> None:
    """Print one line on stderr and exit (bad input: 2)."""
    text = " ".join(str(message).split())
    print(f"endoik: error: {text}", file=sys.stderr)
    raise SystemExit(code)


INTERRUPT_POLL_SECONDS = 0.1
"""How often the main thread checks for Ctrl-C while a command runs."""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``endoik`` console script.

    The command runs in a worker thread while the main thread waits in short
    joins, so Ctrl-C is seen at once even while compiled JAX code (a
    ``while_loop`` that never returns to Python) is running: it prints
    ``endoik: interrupted`` on stderr and ends the process with exit code 130
    (files already written, such as finished atlas tiles, are kept).  Results,
    exceptions and exit codes of the command reach the caller unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        return _main(argv)
    box: dict = {}

    def work():
        try:
            box["value"] = _main(argv)
        except BaseException as exc:  # re-raised in the calling thread
            box["error"] = exc

    worker = threading.Thread(target=work, name="endoik command", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(INTERRUPT_POLL_SECONDS)
    except KeyboardInterrupt:
        _interrupted()
    if "error" in box:
        error = box.pop("error")
        try:
            raise error
        finally:
            del error
    return box["value"]


def _interrupted() -> None:
    """One line on stderr, flush, and leave at once with exit code 130 (128 + SIGINT).

    Worker processes the command started through :mod:`multiprocessing` (the
    atlas's local Dask cluster) are sent SIGTERM first, so none outlives it.
    """
    if "endoik.common.output" in sys.modules:  # no partial picture or animation is left
        sys.modules["endoik.common.output"].discard_partial()
    if "multiprocessing" in sys.modules:
        for child in sys.modules["multiprocessing"].active_children():
            try:
                child.terminate()
            except (OSError, ValueError, AttributeError):
                pass
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    try:
        print("endoik: interrupted", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
    os._exit(130)


_DEBUG = {"on": False}

REPORT = "the project's issue tracker, with the command line and the scene or system file"
"""Where the one line of an internal error asks to report it."""


def _bug(exc: BaseException) -> None:
    """An internal error: one line that says so (exit 1); the traceback with ``--debug``."""
    if _DEBUG["on"]:
        import traceback

        traceback.print_exception(exc)
    else:
        print(
            f"endoik: internal error (a bug, not your input): {type(exc).__name__}: {exc}; "
            f"please report it to {REPORT} (--debug shows the traceback)",
            file=sys.stderr,
        )
    raise SystemExit(1)


def _main(argv: list[str] | None) -> int:
    from ..common.cache import setup_compilation_cache
    from ..common.errors import EndoikError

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
    except OSError as exc:
        if getattr(exc, "filename", None) is None or _DEBUG["on"]:
            _bug(exc)
        fail(f"{exc.filename}: {exc.strerror or exc}", 2)  # a file named by the user
    except Exception as exc:  # anything else is a defect of endoik, not of the input
        _bug(exc)
    code = result if isinstance(result, int) else 0
    if argv is None:
        sys.exit(code)
    return code
