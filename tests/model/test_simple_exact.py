"""Polygon simplicity primitives against exact geometry (segments on binary-fraction coordinates)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from synth.model.simple import segments_cross

from .test_overlap_exact import TOL, _beyond


def exact_cross(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, tol: float) -> bool:
    """Proper crossing by exact rational arithmetic: each segment's ends on opposite sides of the other's line,
    each farther than tol from it."""
    return (_beyond(a, b, c, tol) * _beyond(a, b, d, tol) == -1
            and _beyond(c, d, a, tol) * _beyond(c, d, b, tol) == -1)


Quad = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def _orders(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> list[Quad]:
    """The eight orderings of two segments (either end first, either segment first)."""
    out: list[Quad] = []
    for (p, q), (r, s) in itertools.product(((a, b), (b, a)), ((c, d), (d, c))):
        out += [(p, q, r, s), (r, s, p, q)]
    return out


@pytest.mark.parametrize(("e", "crosses"), [(0.5, False), (1.0, False), (1.5, True), (4.0, True)])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_segments_cross_when_every_end_is_beyond_tol(e: float, crosses: bool, side: float) -> None:
    """A vertical segment whose lower end is e tol past a horizontal one crosses it exactly when e > 1, in all
    eight orderings of the ends and segments and mirrored (exact binary coordinates)."""
    a, b = np.array([0.0, 0.0]), np.array([2.0, 0.0])
    c, d = np.array([1.0, -side * e * TOL]), np.array([1.0, side * 1.0])
    for args in _orders(a, b, c, d):
        assert exact_cross(*args, TOL) == crosses
        assert segments_cross(*args, TOL) == crosses


def test_segments_touching_or_collinear_do_not_cross() -> None:
    """A T-junction (an end on the other segment), a shared end and collinear overlap are not crossings; an X is."""
    cases = [
        ((0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (1.0, 1.0), False),
        ((0.0, 0.0), (2.0, 0.0), (2.0, 0.0), (3.0, 1.0), False),
        ((0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (3.0, 0.0), False),
        ((0.0, 0.0), (2.0, 2.0), (0.0, 2.0), (2.0, 0.0), True),
        ((0.0, 0.0), (2.0, 0.0), (3.0, -1.0), (3.0, 1.0), False),  # the line crosses, the segment does not
    ]
    for a, b, c, d, want in cases:
        for args in _orders(np.array(a), np.array(b), np.array(c), np.array(d)):
            assert segments_cross(*args, TOL) == want


def test_segments_cross_agrees_with_exact_arithmetic_on_random_dyadic_segments() -> None:
    """On random segments with coordinates on a 1/8 grid (many touching and collinear), segments_cross equals
    the exact rational test, for tol 0, 1/16 and 1/8."""
    rng = np.random.default_rng(3)
    for _ in range(400):
        a, b, c, d = (rng.integers(-8, 9, size=2) / 8.0 for _ in range(4))
        if not (np.any(a != b) and np.any(c != d)):
            continue
        for tol in (0.0, 1 / 16, 1 / 8):
            assert segments_cross(a, b, c, d, tol) == exact_cross(a, b, c, d, tol)
