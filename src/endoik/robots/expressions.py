"""The entries of a TOML system file: SymPy expressions checked before SymPy sees them,
then compiled to JAX.

Only the functions in :data:`FUNCTIONS`, the constants in :data:`CONSTANTS`, the
state names and the parameters are accepted, so an entry cannot run code.  Each
entry has at most :data:`MAX_EXPRESSION_CHARS` characters; every part made of
numbers alone is evaluated in floating point first and must be finite with
magnitude at most :data:`MAX_CONSTANT`; every exponent that is a number has
magnitude at most :data:`MAX_EXPONENT`.  So no entry makes SymPy compute a huge
exact integer.
"""

from __future__ import annotations

import ast
import io
import math
import tokenize

from ..common.errors import InputError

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


def compiled_matrix(exprs, args):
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


def compiled_vector(exprs, args):
    """``k(q)``: the list of expressions compiled to a JAX function of the state."""
    import jax.numpy as jnp

    n = len(args)
    k_funcs = [_compile(e, args) for e in exprs]

    def k(q):
        parts = [q[i] for i in range(n)]
        return jnp.stack([_as_float(f(*parts), q) for f in k_funcs])

    return k


def expression(entry, where, symbols, params, states, inputs=()):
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
