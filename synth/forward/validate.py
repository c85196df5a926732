"""Checks of the forward model's inputs: the commanded velocity and the relative tolerance."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError


def _as_velocity(v_c: Any) -> Array:
    try:
        v = np.asarray(v_c, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"the commanded velocity must be three numbers (v_x, v_y, v_q), got {v_c!r}") from exc
    if v.shape != (3,):
        raise InputError(f"the commanded velocity must have shape (3,) = (v_x, v_y, v_q), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"the commanded velocity must be finite, got {v.tolist()}")
    return v


def _check_tol(tol: Any) -> float:
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not math.isfinite(tol) or not 0 < tol < 1:
        raise InputError(f"tol must be a number in (0, 1), got {tol!r}")
    return float(tol)
