"""The C-edge tangent's goal-direction bound at equality and relative to max(1, |toward|), and the second normal in
the degenerate C-edge's error."""

from __future__ import annotations

import pytest

from synth import IllPosedError
from synth.geometry.cedge import c_edge_direction

A, B = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)  # t = unit(A x B) = (0, 0, 1)


def test_goal_direction_exactly_at_the_bound_gives_no_sense():
    """The bound is inclusive: t . toward = 2^-30 = rel_tol max(1, |toward|) exactly (|toward| rounds to 1)."""
    with pytest.raises(IllPosedError, match="orthogonal"):
        c_edge_direction(A, B, (1.0, 0.0, 2.0 ** -30), rel_tol=2.0 ** -30)
    assert c_edge_direction(A, B, (1.0, 0.0, 2.0 ** -29), rel_tol=2.0 ** -30) == (0.0, 0.0, 1.0)


def test_goal_direction_bound_is_absolute_below_unit_length():
    """For |toward| <= 1 the bound is rel_tol itself: t . toward = 1.5e-9 has a sense at rel_tol 1e-9."""
    assert c_edge_direction(A, B, (1.0, 0.0, 1.5e-9), rel_tol=1e-9) == (0.0, 0.0, 1.0)
    assert c_edge_direction(A, B, (0.5, 0.0, -1.5e-9), rel_tol=1e-9) == (-0.0, -0.0, -1.0)


def test_degenerate_c_edge_error_shows_the_second_normal_to_six_decimals():
    """Both nearly parallel normals are named, rounded to 6 decimals."""
    with pytest.raises(IllPosedError, match=r"n'_j = \[0\.123457, 1\.0, 0\.0\] are parallel"):
        c_edge_direction((0.1234567, 1.0, 0.0), (0.12345678, 1.0, 0.0), (0.0, 0.0, 1.0), rel_tol=1e-6)
