"""User-defined systems from a file: TOML with SymPy expressions, or Python.

A TOML file names the states and inputs and gives ``G(q)`` row by row (one
row per state, one entry per input); ``k(q)`` is optional (default
``y = q``)::

    name = "unicycle"
    states = ["x", "y", "theta"]
    inputs = ["v", "omega"]
    G = [
      ["cos(theta)", 0],
      ["sin(theta)", 0],
      [0,            1],
    ]
    k = ["x", "y", "theta"]          # optional
    output_names = ["x", "y", "theta"]  # optional

    [parameters]                     # optional named constants
    l = 0.5

    [defaults]                       # optional
    harmonics = [1, 1]
    lam0 = [1.0, 0.5, -0.2, 0.2, 0.3, -0.1]
    inverse = "extended"             # or "pseudo", "damped"

Entries are SymPy expressions in the state names and parameters (``^`` is a
power), using the functions in :data:`FUNCTIONS` and the constants ``pi`` and
``E``; they are compiled to JAX with :func:`sympy.lambdify`.  Only those
names are accepted, so a system file cannot run code.

**Bounds.**  Each entry is checked on its syntax tree before SymPy sees it:
at most :data:`MAX_EXPRESSION_CHARS` characters; every part made of numbers
alone (``9**9**9**9``, ``9^9^9^9``) is evaluated in floating point first and
must be finite with magnitude at most :data:`MAX_CONSTANT`; every exponent
that is a number has magnitude at most :data:`MAX_EXPONENT`.  So no entry
makes SymPy compute a huge exact integer.

**Time limit.**  A file (TOML or Python) must load within
:data:`LOAD_TIME_LIMIT` seconds (``$ENDOIK_LOAD_TIME_LIMIT`` overrides it);
a file that takes longer, and a Python file that raises, calls
``sys.exit`` or never returns, is reported as an
:class:`~endoik.common.errors.InputError` naming the file.  The loading runs in a
separate thread, which is asked to stop at the limit; Python code stops
there, code blocked inside a C extension (or ``os._exit``) cannot be stopped
that way.

A Python file must define a module-level ``system``: an
:class:`~endoik.model.systems.ControlSystem` (or a function returning one).

Every mistake raises :class:`~endoik.common.errors.InputError` (or its subclass
:class:`~endoik.common.errors.SystemDefinitionError`) naming the file and the entry.
"""

from __future__ import annotations

import ast
import ctypes
import io
import keyword
import math
import os
import threading
import tokenize
from pathlib import Path

from ..common.errors import EndoikError, InputError, SystemDefinitionError

SUFFIXES = (".toml", ".py")

FUNCTIONS = (
    "sin cos tan sec csc cot asin acos atan atan2 sinh cosh tanh asinh acosh atanh "
    "exp log sqrt Abs sign Min Max"
).split()
"""The functions a TOML expression may call."""

CONSTANTS = ("pi", "E")

MAX_EXPRESSION_CHARS = 10_000
"""Longest entry of a TOML system file, in characters."""

MAX_CONSTANT = 1e300
"""Largest magnitude of a number, or of a part of an entry made of numbers alone."""

MAX_EXPONENT = 1000
"""Largest magnitude of an exponent that is a number."""

LOAD_TIME_LIMIT = 30.0
"""Seconds a system file may take to load (``$ENDOIK_LOAD_TIME_LIMIT`` overrides)."""

_KEYS = {"name", "description", "states", "inputs", "G", "k", "output_names", "parameters"}
_KEYS |= {"defaults"}
_DEFAULT_KEYS = {"harmonics", "lam0", "inverse"}


def load(path, argument: str = "system"):
    """Load a system from a ``.toml`` or ``.py`` file.

    Parameters
    ----------
    path : str or Path
    argument : str
        The name used in error messages (``--system`` at the command line).

    Returns
    -------
    ControlSystem
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(argument, "an existing .toml or .py system file", f"{str(path)!r}")
    suffix = path.suffix.lower()
    if suffix == ".toml":
        loader = load_toml
    elif suffix == ".py":
        loader = load_python
    else:
        raise InputError(argument, "a system file ending in .toml or .py", f"{str(path)!r}")
    return within_time_limit(lambda: loader(path), path.name, time_limit())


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


# -- TOML ---------------------------------------------------------------------------


def load_toml(path):
    """Build a :class:`~endoik.model.systems.ControlSystem` from a TOML system file."""
    import tomllib

    path = Path(path)
    where = path.name
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(where, "a readable UTF-8 text file", str(exc)) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(where, "a valid TOML file", str(exc)) from None
    return system_from_dict(data, where=where, default_name=path.stem)


def system_from_dict(data: dict, where: str = "system", default_name: str = "system"):
    """Build a system from the parsed contents of a TOML file (see the module docstring)."""
    enable()
    import sympy as sp

    from ..model.systems import ControlSystem

    _check_keys(data, where)
    states, inputs = _state_and_input_names(data, where)
    params = _parameters(data.get("parameters", {}), f"{where}: parameters", states)
    symbols = {s: sp.Symbol(s, real=True) for s in states}
    parse = _entry_parser(symbols, params, states, inputs)
    g_exprs = _g_expressions(data["G"], where, states, len(inputs), parse)
    k_exprs = _k_expressions(data, where, parse)
    output_names = _output_names(data, where, states, k_exprs)

    args = [symbols[s] for s in states]
    G = _compiled_matrix(g_exprs, args)
    k = None if k_exprs is None else _compiled_vector(k_exprs, args)
    harmonics, lam0, extras = _defaults(data, where, len(inputs))
    return ControlSystem.from_functions(
        G,
        k,
        n_states=len(states),
        name=_system_name(data, where, default_name),
        state_names=states,
        input_names=inputs,
        output_names=output_names,
        default_lam0=lam0,
        default_harmonics=harmonics,
        description=str(data.get("description", f"from {where}")),
        extras=extras,
    )


def _check_keys(data: dict, where: str) -> None:
    """Refuse an unknown top-level key, and a missing ``states``, ``inputs`` or ``G``."""
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise InputError(f"{where}: {unknown[0]}", f"one of the keys {', '.join(sorted(_KEYS))}")
    for key in ("states", "inputs", "G"):
        if key not in data:
            raise InputError(f"{where}: {key}", f"the key '{key}' ({_WHAT[key]})", "nothing")


def _state_and_input_names(data: dict, where: str):
    """The state names and the input names, each distinct, and no name in both."""
    states = _names(data["states"], f"{where}: states")
    inputs = _names(data["inputs"], f"{where}: inputs")
    clash = set(states) & set(inputs)
    if clash:
        raise InputError(f"{where}: inputs", "names different from the state names", min(clash))
    return states, inputs


def _entry_parser(symbols, params, states, inputs):
    """``parse(entry, where)``: one entry of ``G`` or ``k`` as a SymPy expression."""

    def parse(entry, where):
        return _expression(entry, where, symbols, params, states, inputs)

    return parse


def _g_expressions(rows, where: str, states, m: int, parse) -> list[list]:
    """``G(q)`` as ``n`` rows (one per state) of ``m`` expressions (one per input)."""
    n = len(states)
    shape_msg = f"a list of {n} rows (one per state) of {m} entries (one per input)"
    if not isinstance(rows, list) or len(rows) != n:
        got = f"{len(rows)} rows" if isinstance(rows, list) else type(rows).__name__
        raise SystemDefinitionError(f"{where}: G", shape_msg, got)
    exprs = []
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != m:
            got = f"{len(row)} entries" if isinstance(row, list) else repr(row)
            raise SystemDefinitionError(f"{where}: G[{i}] (state {states[i]})", shape_msg, got)
        exprs.append([parse(e, f"{where}: G[{i}][{j}]") for j, e in enumerate(row)])
    return exprs


def _k_expressions(data: dict, where: str, parse) -> list | None:
    """The output map ``k(q)`` as a list of expressions, or ``None`` for ``y = q``."""
    if "k" not in data:
        return None
    k = data["k"]
    if not isinstance(k, list) or not k:
        raise SystemDefinitionError(f"{where}: k", "a non-empty list of expressions", repr(k))
    return [parse(e, f"{where}: k[{i}]") for i, e in enumerate(k)]


def _output_names(data: dict, where: str, states, k_exprs):
    """The output names: given (one per output), the state names for ``y = q``, else ``None``."""
    output_names = data.get("output_names")
    if output_names is not None:
        output_names = _names(output_names, f"{where}: output_names", unique=False)
        r = len(k_exprs) if k_exprs is not None else len(states)
        if len(output_names) != r:
            raise SystemDefinitionError(f"{where}: output_names", f"{r} names", len(output_names))
    elif k_exprs is None:
        output_names = states
    return output_names


def _compiled_matrix(exprs, args):
    """``G(q)``: the matrix of expressions compiled to a JAX function of the state."""
    import jax.numpy as jnp

    n = len(args)
    g_funcs = [[_compile(e, args) for e in row] for row in exprs]

    def G(q):
        parts = [q[i] for i in range(n)]
        return jnp.stack(
            [jnp.stack([_as_float(f(*parts), q) for f in row]) for row in g_funcs], axis=0
        )

    return G


def _compiled_vector(exprs, args):
    """``k(q)``: the list of expressions compiled to a JAX function of the state."""
    import jax.numpy as jnp

    n = len(args)
    k_funcs = [_compile(e, args) for e in exprs]

    def k(q):
        parts = [q[i] for i in range(n)]
        return jnp.stack([_as_float(f(*parts), q) for f in k_funcs])

    return k


def _defaults(data: dict, where: str, m: int):
    """The ``[defaults]`` table: harmonics per input, ``λ0`` and the extras (default inverse)."""
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict):
        raise InputError(f"{where}: defaults", "a table", repr(defaults))
    bad = sorted(set(defaults) - _DEFAULT_KEYS)
    if bad:
        raise InputError(
            f"{where}: defaults.{bad[0]}", f"one of {', '.join(sorted(_DEFAULT_KEYS))}"
        )
    harmonics = defaults.get("harmonics")
    if harmonics is not None:
        harmonics = _int_list(harmonics, f"{where}: defaults.harmonics", m)
    lam0 = _default_lam0(defaults.get("lam0"), harmonics, where)
    extras = {}
    if "inverse" in defaults:
        from ..inverses.right import INVERSE_NAMES as INVERSES

        if defaults["inverse"] not in INVERSES:
            raise InputError(
                f"{where}: defaults.inverse", f"one of {', '.join(INVERSES)}", defaults["inverse"]
            )
        extras["default_inverse"] = defaults["inverse"]
    return harmonics, lam0, extras


def _default_lam0(lam0, harmonics, where: str):
    """``defaults.lam0`` as a tuple of ``p`` floats, ``p`` given by ``defaults.harmonics``."""
    if lam0 is None:
        return None
    from ..common.validate import as_vector

    if harmonics is None:
        raise InputError(f"{where}: defaults.lam0", "defaults.harmonics to go with it")
    p = sum(1 + 2 * h for h in harmonics)
    return tuple(as_vector(lam0, f"{where}: defaults.lam0", p).tolist())


def _system_name(data: dict, where: str, default_name: str) -> str:
    """``name``, or ``default_name`` (the file's stem) when the file gives none."""
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{where}: name", "a non-empty string", repr(name))
    return name


_WHAT = {
    "states": "the list of state names",
    "inputs": "the list of input names",
    "G": "G(q) as rows of expressions, one row per state",
}


def enable():
    from ..common.x64 import enable_x64

    enable_x64()


def _names(value, where, unique=True):
    if not isinstance(value, list) or not value:
        raise InputError(where, "a non-empty list of names", repr(value))
    for v in value:
        if not isinstance(v, str) or not v.isidentifier() or keyword.iskeyword(v):
            raise InputError(where, "names that are identifiers (letters, digits, _)", repr(v))
        if v in FUNCTIONS or v in CONSTANTS or v.startswith("_"):
            raise InputError(where, "names that are not function or constant names", repr(v))
    if unique and len(set(value)) != len(value):
        dup = next(v for v in value if value.count(v) > 1)
        raise InputError(where, "distinct names", f"{dup!r} twice")
    return tuple(value)


def _parameters(value, where, states):
    if not isinstance(value, dict):
        raise InputError(where, "a table of name = number", repr(value))
    out = {}
    for key, v in value.items():
        _names([key], where)
        if key in states:
            raise InputError(f"{where}.{key}", "a name different from the state names", key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise InputError(f"{where}.{key}", "a finite number", repr(v))
        out[key] = float(v)
    return out


def _int_list(value, where, length):
    if (
        not isinstance(value, list)
        or len(value) != length
        or any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in value)
    ):
        raise InputError(where, f"{length} integers >= 0 (harmonics per input)", repr(value))
    return tuple(value)


def _expression(entry, where, symbols, params, states, inputs=()):
    """Parse one entry: a number or a string in the allowed names only."""
    import sympy as sp

    if isinstance(entry, bool):
        raise InputError(where, "a number or an expression string", repr(entry))
    if isinstance(entry, int | float):
        if not math.isfinite(entry):
            raise InputError(where, "a finite number", repr(entry))
        return sp.Float(entry)
    if not isinstance(entry, str) or not entry.strip():
        raise InputError(where, "a number or an expression string", repr(entry))
    text = entry.strip()
    allowed = ", ".join(states + tuple(params))
    if len(text) > MAX_EXPRESSION_CHARS:
        raise InputError(
            where, f"an expression of at most {MAX_EXPRESSION_CHARS} characters", len(text)
        )
    _check_tokens(text, where, symbols, params, inputs, allowed)
    _check_bounds(text, where)
    return _sympy_expression(text, where, symbols, params, allowed)


def _check_tokens(text, where, symbols, params, inputs, allowed: str) -> None:
    """Refuse unknown functions and names, the inputs, and anything but arithmetic."""
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, IndentationError, SyntaxError) as exc:
        raise InputError(where, "an expression that parses", f"{text!r} ({exc})") from None
    for pos, tok in enumerate(tokens):
        if tok.type == tokenize.NAME:
            following = tokens[pos + 1].string if pos + 1 < len(tokens) else ""
            if following == "(":
                if tok.string not in FUNCTIONS:
                    raise InputError(
                        where,
                        f"functions among {', '.join(FUNCTIONS)}",
                        f"unknown function {tok.string!r} in {text!r}",
                    )
            elif tok.string not in symbols and tok.string not in params:
                _check_name(tok.string, text, where, inputs, allowed)
        elif tok.type == tokenize.OP and tok.string in (".", "[", "]", "{", "}", ":", ";", "="):
            raise InputError(where, "an arithmetic expression", f"{text!r}")
        elif tok.type == tokenize.ERRORTOKEN and tok.string.strip():
            raise InputError(where, "an expression that parses", f"{text!r}")


def _check_name(name: str, text: str, where, inputs, allowed: str) -> None:
    """Refuse a name that is neither a state, a parameter nor a constant."""
    if name in inputs:
        raise InputError(
            where,
            f"an expression in the states and parameters ({allowed}); "
            "G(q) and k(q) do not depend on the inputs",
            f"the input {name!r} in {text!r}",
        )
    if name not in CONSTANTS:
        raise InputError(
            where,
            f"an expression in the states and parameters ({allowed})",
            f"unknown symbol {name!r} in {text!r}",
        )


def _sympy_expression(text: str, where, symbols, params, allowed: str):
    """Parse checked ``text`` with SymPy (``^`` a power); refuse complex or infinite results."""
    import sympy as sp
    from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations

    namespace = {f: getattr(sp, f) for f in FUNCTIONS}
    namespace.update(pi=sp.pi, E=sp.E, Integer=sp.Integer, Float=sp.Float)
    namespace.update(Rational=sp.Rational, Symbol=sp.Symbol)
    local = dict(symbols)
    local.update({k: sp.Float(v) for k, v in params.items()})
    try:
        expr = parse_expr(
            text,
            local_dict=local,
            global_dict=namespace,
            transformations=standard_transformations + (convert_xor,),
        )
    except Exception as exc:  # SymPy raises many kinds for malformed text
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(where, "an expression that parses", f"{text!r} ({message})") from None
    if not isinstance(expr, sp.Expr):
        raise InputError(where, "an arithmetic expression", f"{text!r}")
    if expr.has(sp.I, sp.zoo, sp.oo, sp.nan, -sp.oo):
        raise InputError(where, "a real, finite expression", f"{text!r}")
    extra = expr.free_symbols - set(symbols.values())
    if extra:
        raise InputError(where, f"an expression in ({allowed})", f"unknown symbol {extra.pop()}")
    return expr


def _check_bounds(text: str, where: str) -> None:
    """Refuse an entry whose numbers alone would make SymPy build a huge number.

    Walks the Python syntax tree of ``text`` (``^`` read as ``**``): only
    numbers, names, ``+ - * / **`` and calls; every sub-expression made of
    numbers alone is evaluated in floating point and must be finite with
    ``|value| <= MAX_CONSTANT``; a numeric exponent must satisfy
    ``|k| <= MAX_EXPONENT``.
    """
    try:
        tree = ast.parse(text.replace("^", "**"), mode="eval")
        _bounded_value(tree.body, where, text)
    except SyntaxError as exc:
        raise InputError(where, "an expression that parses", f"{text!r} ({exc.msg})") from None
    except (RecursionError, MemoryError):
        raise InputError(where, "an expression nested less deeply", f"{text[:60]!r}…") from None


_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


def _bounded_value(node, where: str, text: str) -> float | None:
    """The float value of a numbers-only ``node``; ``None`` when it involves a name."""
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise InputError(where, "an arithmetic expression", f"{text!r}")
        return _checked(node.value, where, text)
    if isinstance(node, ast.Name):
        return None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd | ast.USub):
        value = _bounded_value(node.operand, where, text)
        return None if value is None else (-value if isinstance(node.op, ast.USub) else value)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left = _bounded_value(node.left, where, text)
        right = _bounded_value(node.right, where, text)
        if isinstance(node.op, ast.Pow) and right is not None and abs(right) > MAX_EXPONENT:
            raise InputError(
                where, f"numeric exponents of magnitude at most {MAX_EXPONENT}", f"{text!r}"
            )
        if left is None or right is None:
            return None
        try:
            value = _BINARY[type(node.op)](left, right)
        except ZeroDivisionError:
            raise InputError(
                where, "a finite expression (no division by zero)", f"{text!r}"
            ) from None
        except OverflowError:
            value = math.inf
        if isinstance(value, complex):
            return None  # SymPy decides (and a complex entry is refused after parsing)
        return _checked(value, where, text)
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
            raise InputError(where, f"functions among {', '.join(FUNCTIONS)}", f"{text!r}")
        for arg in node.args:
            _bounded_value(arg, where, text)
        return None
    raise InputError(where, "an arithmetic expression (numbers, names, + - * / ^)", f"{text!r}")


def _checked(value, where: str, text: str) -> float:
    try:
        value = float(value)
    except OverflowError:
        value = math.inf
    if not (math.isfinite(value) and abs(value) <= MAX_CONSTANT):
        raise InputError(
            where,
            f"numbers (and parts made of numbers alone) of magnitude at most {MAX_CONSTANT:g}",
            f"{text!r}",
        )
    return value


def _compile(expr, args):
    import sympy as sp

    return sp.lambdify(args, expr, modules="jax")


def _as_float(value, q):
    import jax.numpy as jnp

    return jnp.asarray(value, dtype=q.dtype)


# -- Python -------------------------------------------------------------------------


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
