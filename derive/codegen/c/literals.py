"""C literals in the target precision, without SymPy (the renderer uses them too)."""

from __future__ import annotations

import math
import struct
from typing import Literal

Precision = Literal["double", "float"]


def to_float32(v: float) -> float:
    return struct.unpack("f", struct.pack("f", v))[0]


def float32_literal(value: float) -> str:
    """The shortest decimal that reads back as the float32 nearest ``value``, with ``f``."""
    target = to_float32(value)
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
    text = repr(float(value))
    return text if ("." in text or "e" in text or "inf" in text) else text + ".0"


def literal(precision: Precision, value: float) -> str:
    return float32_literal(float(value)) if precision == "float" else double_literal(value)
