"""Argument checks of the public API: each returns the checked value or raises :class:`~synth.errors.InputError`
naming the argument, its value and what would be valid.

The checks are meant for the public entry points, not for the control-rate inner loops.
"""

from __future__ import annotations

import math
import numbers
import reprlib
from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError

#: Most worker processes one call may start (``sweep(workers=...)``, ``synth compare --jobs``).
MAX_PROCESSES = 256

_SHOW = reprlib.Repr()
_SHOW.maxlevel, _SHOW.maxlist, _SHOW.maxtuple, _SHOW.maxdict = 4, 8, 8, 8
_SHOW.maxstring, _SHOW.maxother, _SHOW.maxlong = 60, 60, 40


def show(value: Any) -> str:
    """``repr(value)`` shortened for an error message (deep or long values are elided with ``...``)."""
    if isinstance(value, np.ndarray):
        value = value.tolist() if value.size <= 64 else value
    return _SHOW.repr(value)


def is_number(value: Any) -> bool:
    """Whether ``value`` is a real number (int, float, numpy scalar), booleans excluded."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_number(value: Any, what: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
                 why: str = "") -> float:
    """``value`` as a finite float in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``), else :class:`InputError`
    naming ``what`` (and ``why``, the reason for the range)."""
    if not is_number(value):
        raise InputError(f"{what} must be a number, got {type(value).__name__} {show(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise InputError(f"{what} = {show(value)} is beyond the floating-point range") from None
    if not math.isfinite(x):
        raise InputError(f"{what} = {x!r} must be finite")
    if x < lo or x > hi or (lo_open and x == lo):
        if hi < math.inf:
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
        else:
            rng = f"> {lo:g}" if lo_open else f">= {lo:g}"
        raise InputError(f"{what} = {x!r} is out of range: valid {rng}" + (f" ({why})" if why else ""))
    return x


def check_index(value: Any, n: int, what: str) -> int:
    """``value`` as an integer index into ``n`` items (``0 .. n - 1``), else :class:`InputError`."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputError(f"{what} must be an integer index, got {type(value).__name__} {show(value)}")
    k = int(value)
    if not 0 <= k < n:
        raise InputError(f"{what} = {k} is out of range: valid 0..{n - 1}")
    return k


def check_count(value: Any, what: str, lo: int = 1, hi: int | None = None) -> int:
    """``value`` as an integer in ``[lo, hi]`` (no upper bound when ``hi`` is None), else :class:`InputError`."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputError(f"{what} must be an integer, got {type(value).__name__} {show(value)}")
    k = int(value)
    if k < lo or (hi is not None and k > hi):
        raise InputError(f"{what} = {k} is out of range: valid {lo}..{hi}" if hi is not None
                         else f"{what} = {k} is out of range: valid >= {lo}")
    return k


def check_vector(value: Any, what: str, n: int = 3) -> Array:
    """``value`` as a finite float array of shape ``(n,)``, else :class:`InputError`."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{what} must be {n} numbers, got {show(value)}") from None
    if v.shape != (n,):
        raise InputError(f"{what} must have shape ({n},), got shape {v.shape}: {show(value)}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{what} must be finite, got {v.tolist()}")
    return v


def check_choice(value: Any, choices: tuple[Any, ...], what: str) -> Any:
    """``value`` if it is one of ``choices``, else :class:`InputError` listing them."""
    if not isinstance(value, (str, type(None), int)) or value not in choices:
        raise InputError(f"{what} = {show(value)}; valid: {', '.join(repr(c) for c in choices)}")
    return value


def check_instance(value: Any, kind: type, what: str) -> Any:
    """``value`` if it is a ``kind``, else :class:`InputError`."""
    if not isinstance(value, kind):
        article = "an" if kind.__name__[0] in "AEIOU" else "a"
        raise InputError(f"{what} must be {article} {kind.__name__}, got {type(value).__name__} {show(value)}")
    return value
