"""Numbers as plain text for messages: ``0.07`` and ``(0.1, -0.02)``, never
``np.float64(0.07000000029802322)``.

NumPy 2 prints its scalars with their type (``repr(np.float64(0.1))`` is ``np.float64(0.1)``),
so a message that interpolates a point read from an array, or a tuple of such values, turns
unreadable; metrics files that store such messages (a failed episode's ``reason``) too.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["plain"]


def plain(value: Any, digits: int = 4) -> str:
    """``value`` as plain text: numbers with ``digits`` significant digits, points and arrays as
    ``(x, y)`` tuples of such numbers, anything else as ``repr``.

    Args:
        value: a number (Python or NumPy), a sequence or array of numbers, or anything else.
        digits: significant digits of non-integer numbers.
    """
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        f = float(value)
        if not math.isfinite(f):
            return str(f)
        if f.is_integer() and abs(f) < 1e15:
            return f"{f:.1f}"
        return f"{f:.{digits}g}"
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return plain(tuple(value.tolist()), digits) if value.ndim else plain(value.item(), digits)
    if isinstance(value, list | tuple) and all(
            isinstance(v, int | float | np.number | list | tuple | np.ndarray) for v in value):
        inner = ", ".join(plain(v, digits) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    return repr(value)
