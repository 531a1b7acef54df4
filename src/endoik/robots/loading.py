"""Loading a system file within a time limit, and Python system files.

A file must load within :data:`LOAD_TIME_LIMIT` seconds
(``$ENDOIK_LOAD_TIME_LIMIT`` overrides it); the loading runs in a separate
thread, which is asked to stop at the limit.  A Python file must define a
module-level ``system``: a :class:`~endoik.model.systems.ControlSystem` (or a
function returning one).
"""

from __future__ import annotations

import ctypes
import math
import os
import threading
from pathlib import Path

from ..common.errors import EndoikError, InputError

LOAD_TIME_LIMIT = 30.0
"""Seconds a system file may take to load (``$ENDOIK_LOAD_TIME_LIMIT`` overrides)."""


def time_limit() -> float:
    """:data:`LOAD_TIME_LIMIT`, or ``$ENDOIK_LOAD_TIME_LIMIT`` when set."""
    text = os.environ.get("ENDOIK_LOAD_TIME_LIMIT", "").strip()
    if not text:
        return LOAD_TIME_LIMIT
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0):
        raise InputError("ENDOIK_LOAD_TIME_LIMIT", "a number of seconds > 0", repr(text))
    return value


class _LoadTimeout(BaseException):
    """Raised inside a loading thread that ran past its time limit (not an ``Exception``)."""


def within_time_limit(fn, where: str, seconds: float):
    """Run ``fn()`` in a thread; its result, its exception, or InputError after ``seconds``.

    A thread still running at the limit is asked to stop (an asynchronous
    exception, honoured by Python code) and left behind as a daemon.
    """
    box = {}

    def run():
        try:
            box["value"] = fn()
        except _LoadTimeout:
            pass
        except BaseException as exc:  # handed to the caller
            box["error"] = exc

    worker = threading.Thread(target=run, name=f"loading {where}", daemon=True)
    worker.start()
    worker.join(seconds)
    if worker.is_alive():
        ctypes.pythonapi.PyThreadState_SetAsyncExc(
            ctypes.c_ulong(worker.ident), ctypes.py_object(_LoadTimeout)
        )
        raise InputError(
            where,
            f"a system file that loads within {seconds:g} s",
            f"still loading after {seconds:g} s",
        )
    if "error" in box:
        raise box["error"]
    return box["value"]


def load_python(path):
    """Import a Python file and return its module-level ``system``."""
    import importlib.util
    import sys

    from ..model.systems import ControlSystem

    path = Path(path).resolve()
    where = path.name
    module_name = f"endoik_user_system_{abs(hash(str(path)))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise InputError(where, "an importable Python file", str(path))
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except InputError as exc:
        raise type(exc)(f"{where}: {exc.argument}", exc.expected, exc.got) from None
    except EndoikError:
        raise
    except SyntaxError as exc:
        raise InputError(
            where, "valid Python", f"SyntaxError line {exc.lineno}: {exc.msg}"
        ) from None
    except SystemExit as exc:
        raise InputError(
            where, "a Python file that defines `system` without exiting", f"sys.exit({exc.code!r})"
        ) from None
    except _LoadTimeout:
        raise
    except BaseException as exc:  # the file's own doing: a user's Ctrl-C reaches another thread
        raise InputError(where, "a Python file that runs", _described(exc)) from None
    finally:
        sys.modules.pop(module_name, None)
    if not hasattr(module, "system"):
        raise InputError(
            where, "a module-level `system` (an endoik ControlSystem)", "no `system` defined"
        )
    system = module.system
    if callable(system) and not isinstance(system, ControlSystem):
        system = _called_factory(system, where)
    if not isinstance(system, ControlSystem):
        raise InputError(f"{where}: system", "an endoik ControlSystem", type(system).__name__)
    return system


def _called_factory(factory, where: str):
    """The result of a file's ``system()`` function; its failures as an InputError."""
    try:
        return factory()
    except EndoikError:
        raise
    except _LoadTimeout:
        raise
    except SystemExit as exc:
        raise InputError(
            f"{where}: system()",
            "a function that returns a ControlSystem without exiting",
            f"sys.exit({exc.code!r})",
        ) from None
    except BaseException as exc:
        raise InputError(
            f"{where}: system()", "a function that returns a ControlSystem", _described(exc)
        ) from None


def _described(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
