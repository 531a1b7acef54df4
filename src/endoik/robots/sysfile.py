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
power), using the functions in :data:`~endoik.robots.expressions.FUNCTIONS`
and the constants ``pi`` and ``E``; they are compiled to JAX with
:func:`sympy.lambdify`.  Only those names are accepted, so a system file
cannot run code.

**Bounds.**  Each entry is checked on its syntax tree before SymPy sees it
(:mod:`~endoik.robots.expressions`): its length, every part made of numbers
alone and every exponent that is a number are bounded, so no entry makes SymPy
compute a huge exact integer.

**Time limit.**  A file (TOML or Python) must load within
:data:`~endoik.robots.loading.LOAD_TIME_LIMIT` seconds (``$ENDOIK_LOAD_TIME_LIMIT`` overrides it);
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

import keyword
import math
from pathlib import Path

from ..common.errors import InputError, SystemDefinitionError
from .expressions import CONSTANTS, FUNCTIONS, compiled_matrix, compiled_vector, expression
from .loading import load_python, time_limit, within_time_limit

SUFFIXES = (".toml", ".py")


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
    G = compiled_matrix(g_exprs, args)
    k = None if k_exprs is None else compiled_vector(k_exprs, args)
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
        return expression(entry, where, symbols, params, states, inputs)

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
