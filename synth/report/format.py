"""Numbers and vectors for display in the report: ``-`` for a missing value, ``inf`` spelled out, a true minus sign."""

from __future__ import annotations

import math
from collections.abc import Sequence


def _norm(v: Sequence[float]) -> float:
    return math.sqrt(sum(float(x) ** 2 for x in v))


def num(x: float | None, fmt: str = ".4g") -> str:
    """A number for display: ``-`` for None or nan, ``inf`` for infinity, ``0`` for exact zero."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    x = float(x) + 0.0  # no "-0"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:{fmt}}".replace("-", "\u2212")


def vec(v: Sequence[float] | None, fmt: str = "+.4g") -> str:
    """A vector ``(a, b, c)``."""
    if not v:
        return "-"
    return "(" + ", ".join(num(x, fmt) for x in v) + ")"


#: Below this, a difference between two computed vectors is rounding (machine zero): printed ``< 1e-12``.
MACHINE_ZERO = 1e-12


def tiny(x: float | None, fmt: str = ".4g") -> str:
    """:func:`num`, with a nonzero value below :data:`MACHINE_ZERO` printed ``< 1e-12`` (rounding, not a digit)."""
    if x is not None and not math.isnan(x) and 0 < abs(x) < MACHINE_ZERO:
        return "< 1e-12"
    return num(x, fmt)


def pct(x: float) -> str:
    """A ratio as a percentage; a ratio below :data:`MACHINE_ZERO` is rounding and reads ``< 1e-12``."""
    if math.isnan(x):
        return "-"
    if 0 < abs(x) < MACHINE_ZERO:
        return "< 1e-12"
    return num(100 * x, ".0f" if abs(100 * x) >= 10 else ".2g") + "\u00a0%"


def _mark(ok: bool) -> str:
    return "\u2713" if ok else "\u2717"


def _sub(a: Sequence[float], b: Sequence[float]) -> list[float]:
    return [float(x) - float(y) for x, y in zip(a, b, strict=True)] if a and b else []


def _modes(m: Sequence[str]) -> str:
    return ", ".join(m) if m else "-"


def _angle(a: Sequence[float], b: Sequence[float]) -> float:
    na, nb = _norm(a), _norm(b)
    if na == 0 or nb == 0:
        return math.nan
    c = sum(x * y for x, y in zip(a, b, strict=True)) / (na * nb)
    return math.acos(max(-1.0, min(1.0, c)))
