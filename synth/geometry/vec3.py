"""Plain-float 3-vector arithmetic for the hot paths (commands at control rate).

Tuples of three floats; a numpy call costs about 1-20 us, a few dozen float operations about
3 us, so the per-step command math is written here instead of with numpy arrays.
"""

from __future__ import annotations

import math

from synth._types import Vec3


def dot(a: Vec3, b: Vec3) -> float:
    """``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    """``a x b``."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Vec3) -> float:
    """``|a|``."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def axpy(s: float, a: Vec3, b: Vec3) -> Vec3:
    """``s a + b``."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


def scale(s: float, a: Vec3) -> Vec3:
    """``s a``."""
    return (s * a[0], s * a[1], s * a[2])
