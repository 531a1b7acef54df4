"""JSON for results: NumPy values become plain numbers, NaN and inf become ``null``.

JSON has no NaN.  A run that ended ``non_finite`` or ``singular`` may carry
non-finite numbers; every JSON endoik writes goes through :func:`plain`, so
that it is valid JSON that any tool can read.
"""

from __future__ import annotations

import json
import math

import numpy as np


def plain(obj):
    """``obj`` with NumPy arrays and scalars as Python values and non-finite floats as ``None``."""
    if isinstance(obj, dict):
        return {k: plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, np.generic):
        return plain(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def dumps(obj, **kwargs) -> str:
    """``json.dumps`` of :func:`plain` (indented by 2 unless told otherwise)."""
    kwargs.setdefault("indent", 2)
    return json.dumps(plain(obj), allow_nan=False, **kwargs)
