"""_gram_solve's refusal threshold: a squared pivot exactly at PIVOT_REL times the largest diagonal is refused, and
the first pivot of two rows is judged like the others."""

from __future__ import annotations

import pytest

from synth.commands.qp.kkt_point import PIVOT_REL, _gram_solve

#: Rows (X, 0, 0), (0, Y, 0) with Y * Y == PIVOT_REL * (X * X) exactly in floating point (found by search).
X, Y = 1.000000000001819, 1.000000000001819e-05


def test_the_tie_is_exact() -> None:
    """The inputs below really sit on the threshold (the test of the test)."""
    assert Y * Y == PIVOT_REL * (X * X)


@pytest.mark.parametrize("rows", [[(X, 0.0, 0.0), (0.0, Y, 0.0)], [(X, 0.0, 0.0), (0.0, Y, 0.0), (0.0, 0.0, X)]])
def test_a_squared_pivot_at_the_threshold_is_refused(rows: list[tuple[float, float, float]]) -> None:
    """Two rows and three rows whose second squared pivot equals PIVOT_REL times the largest diagonal: refused; with
    the small row 1.01 times longer (the pivot 1.02 times above the threshold): solved, z = (b_0 / X, b_1 / Y)."""
    b = (1.0, 2.0, 3.0)
    assert _gram_solve(rows, b) is None
    bigger = [r if r[1] == 0.0 else (0.0, 1.01 * Y, 0.0) for r in rows]
    z = _gram_solve(bigger, b)
    assert z is not None
    assert z[0] == pytest.approx(b[0] / X, rel=1e-12) and z[1] == pytest.approx(b[1] / (1.01 * Y), rel=1e-9)


@pytest.mark.parametrize(("first", "refused"), [(1e-6, True), (1e-4, False)])
def test_the_first_pivot_of_two_rows_is_judged_against_the_largest_diagonal(first: float, refused: bool) -> None:
    """Rows (f, 0, 0), (0, 1, 0): the first squared pivot f^2 is 1e-12 (refused, below PIVOT_REL = 1e-10 of the
    largest diagonal 1) or 1e-8 (solved) - as the same rows with a third (0, 0, 1) are."""
    b = (1.0, 2.0, 3.0)
    two = _gram_solve([(first, 0.0, 0.0), (0.0, 1.0, 0.0)], b)
    three = _gram_solve([(first, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)], b)
    assert (two is None) == (three is None) == refused
    if two is not None:
        assert two[0] == pytest.approx(1.0 / first, rel=1e-12) and two[1] == pytest.approx(2.0, rel=1e-12)
