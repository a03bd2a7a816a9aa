"""C literals in the target precision, without SymPy (the renderer uses them too)."""

from __future__ import annotations

import math
import struct
from typing import Literal

Precision = Literal["double", "float"]


def to_float32(v: float) -> float:
    """``v`` rounded to float32 as C's conversion does: beyond float's range, +-inf."""
    try:
        return struct.unpack("f", struct.pack("f", v))[0]
    except OverflowError:  # struct refuses exactly where the conversion gives inf
        return math.copysign(math.inf, v)


def _infinity(value: float, suffix: str) -> str:
    # math.h's INFINITY is a float constant expression; a double context widens it exactly.
    return (
        ("-INFINITY" if value < 0 else "INFINITY")
        if suffix == "f"
        else ("-(double)INFINITY" if value < 0 else "(double)INFINITY")
    )


def float32_literal(value: float) -> str:
    """The shortest decimal that reads back as the float32 nearest ``value``, with ``f``
    (INFINITY where it is beyond float's range: a packed column of an extreme world)."""
    target = to_float32(value)
    if math.isinf(target):
        return _infinity(target, "f")
    if target == 0.0:  # int() would drop the sign of -0.0 (pack's -s/b at s = 0 keeps it)
        return "-0.0f" if math.copysign(1.0, target) < 0 else "0.0f"
    if target == int(target) and abs(target) < 2.0**24:
        return f"{int(target)}.0f"
    for digits in range(1, 10):
        text = f"{target:.{digits}g}"
        if to_float32(float(text)) == target:
            break
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text + "f"


def double_literal(value: float) -> str:
    """``repr`` of the double: the shortest decimal that reads back exactly."""
    if math.isinf(value):
        return _infinity(value, "")
    text = repr(float(value))
    return text if ("." in text or "e" in text) else text + ".0"


def literal(precision: Precision, value: float) -> str:
    return float32_literal(float(value)) if precision == "float" else double_literal(value)
