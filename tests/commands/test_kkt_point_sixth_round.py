"""_gram_solve of synth.commands.qp.kkt_point from first principles: the normal equations (E E^T) z = E b and numpy's
least squares on well-conditioned rows at every scale, and the PIVOT_REL refusal on both sides of the threshold for
each Cholesky pivot, on rows whose squared pivots are exact (powers of two, exact rigid scalings)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from synth._types import Vec3
from synth.commands.qp.kkt_point import PIVOT_REL, _gram_solve

SCALES = (-30, -20, -10, 0, 10, 20, 30)  # rows scaled by 2**k: about 1e-9 .. 1e9, exactly


def _rows(A: np.ndarray) -> list[Vec3]:
    return [(float(r[0]), float(r[1]), float(r[2])) for r in A]


def _well_conditioned(rng: np.random.Generator, r: int) -> np.ndarray:
    while True:
        A = rng.normal(size=(r, 3))
        if np.linalg.cond(A @ A.T) < 1e2:
            return A


@pytest.mark.parametrize("r", [1, 2, 3])
@pytest.mark.parametrize("k", [-9, -6, -3, 0, 3, 6, 9])
def test_gram_solve_meets_the_normal_equations_and_least_squares_at_every_scale(r: int, k: int) -> None:
    """Random well-conditioned rows scaled by 10^k: z solves (E E^T) z = E b to rounding, equals numpy's
    lstsq(E^T, b) (E^T z is b's projection onto the row space) and scales as 1/s with the rows."""
    rng = np.random.default_rng(100 * r + k + 50)
    s = 10.0 ** k
    for _ in range(20):
        A = _well_conditioned(rng, r)
        b = rng.normal(size=3)
        E = A * s
        z = _gram_solve(_rows(E), (float(b[0]), float(b[1]), float(b[2])))
        assert z is not None and len(z) == r
        zz = np.array(z)
        G = E @ E.T
        np.testing.assert_allclose(G @ zz, E @ b, rtol=0.0, atol=float(1e-12 * np.linalg.norm(G) * np.linalg.norm(zz)
                                   + 1e-12 * np.linalg.norm(E @ b)))
        ref = np.linalg.lstsq(E.T, b, rcond=None)[0]
        np.testing.assert_allclose(zz, ref, rtol=0.0, atol=float(1e-11 * np.linalg.norm(ref)))
        z1 = _gram_solve(_rows(A), (float(b[0]), float(b[1]), float(b[2])))
        assert z1 is not None
        np.testing.assert_allclose(zz * s, np.array(z1), rtol=0.0, atol=float(1e-11 * np.linalg.norm(z1)))


@pytest.mark.parametrize("k", SCALES)
def test_a_single_nonzero_row_is_solved_at_every_scale(k: int) -> None:
    """One row e (any length 2^k): z = e.b / |e|^2, so that b - z e is orthogonal to e; a zero row is refused."""
    e = (3.0 * 2.0 ** k, -2.0 * 2.0 ** k, 0.5 * 2.0 ** k)
    for b in [(0.3, -0.7, 0.2), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]:
        z = _gram_solve([e], b)
        assert z is not None and len(z) == 1
        exact = (sum((Fraction(x) * Fraction(y) for x, y in zip(e, b, strict=True)), Fraction(0))
                 / sum((Fraction(x) ** 2 for x in e), Fraction(0)))
        assert abs(Fraction(z[0]) - exact) <= abs(exact) * Fraction(1, 2 ** 50)
        v = np.array(b) - z[0] * np.array(e)
        assert abs(float(np.dot(v, e))) <= 1e-14 * np.linalg.norm(e)
    assert _gram_solve([(0.0, 0.0, 0.0)], (0.3, -0.7, 0.2)) is None


def test_a_zero_first_row_of_two_is_refused() -> None:
    """Two rows, the first zero (a first squared pivot 0, exactly singular E E^T): refused, never a division."""
    for f in [(0.0, 1.0, 0.0), (0.3, -0.7, 0.2), (0.0, 0.0, 0.0)]:
        assert _gram_solve([(0.0, 0.0, 0.0), f], (0.3, -0.7, 0.2)) is None
    assert _gram_solve([(1e-200, 0.0, 0.0), (0.0, 1.0, 0.0)], (0.3, -0.7, 0.2)) is None  # |e|^2 underflows to 0


def _straddle(x: Fraction) -> tuple[Fraction, Fraction]:
    """Powers of four in (x/8, x/2] and in [2x, 8x): squared lengths of exact rows clearly below and above x."""
    j = math.floor(math.log(float(x), 4))
    lo = Fraction(4) ** j
    while lo > x / 2:
        lo /= 4
    while lo * 4 <= x / 2:
        lo *= 4
    hi = lo
    while hi < 2 * x:
        hi *= 4
    return lo, hi


def _check(E: list[Vec3], b: Vec3, pivots: list[Fraction], dmax: Fraction, q: int, refused: bool) -> None:
    """The refusal is exactly "pivot q is <= PIVOT_REL dmax"; a solved system meets the normal equations."""
    assert all(p > 2 * Fraction(PIVOT_REL) * dmax for i, p in enumerate(pivots) if i != q)
    assert (pivots[q] < Fraction(PIVOT_REL) * dmax / 2) == refused
    assert (pivots[q] > 2 * Fraction(PIVOT_REL) * dmax) == (not refused)
    z = _gram_solve(E, b)
    assert (z is None) == refused
    if z is not None:
        A = np.array(E)
        G = A @ A.T
        np.testing.assert_allclose(G @ np.array(z), A @ np.array(b), rtol=0.0,
                                   atol=float(1e-6 * np.linalg.norm(G) * np.linalg.norm(z)))


# Unit lower-triangular mixings T (dyadic entries): the rows T E of orthogonal rows E have E E^T's LDL^T factor T, so
# the squared Cholesky pivots of (T E)(T E)^T are exactly the squared lengths of E's rows (exact arithmetic here).
MIX3 = [((1, 0, 0), (0, 1, 0), (0, 0, 1)), ((1, 0, 0), (1, 1, 0), (-1, 2, 1)), ((1, 0, 0), (-2, 1, 0), (1, 1, 1))]


def _mixed(T: tuple[tuple[float, ...], ...], d: list[Fraction], k: int) -> tuple[list[Vec3], Fraction]:
    """Rows T E (E: axis rows of squared lengths d, scaled by 2^k) and the largest diagonal entry of their Gram
    matrix, exactly."""
    ell = [2.0 ** k * math.sqrt(float(x)) for x in d]  # d are powers of four: exact square roots
    assert all(Fraction(x) ** 2 == Fraction(4) ** k * y for x, y in zip(ell, d, strict=True))
    n = len(d)
    E: list[Vec3] = []
    for i in range(n):
        row = [0.0, 0.0, 0.0]
        for j in range(n):
            row[j] = T[i][j] * ell[j]
            assert Fraction(row[j]) == Fraction(T[i][j]) * Fraction(ell[j])
        E.append((row[0], row[1], row[2]))
    dmax = max(sum((Fraction(T[i][j]) ** 2 * Fraction(4) ** k * d[j] for j in range(n)), Fraction(0)) for i in range(n))
    return E, dmax


@pytest.mark.parametrize("k", SCALES)
@pytest.mark.parametrize("t", [0.0, 0.5, -0.25, 2.0, -3.0, 1024.0])  # |t| < 1: the first row is the longer one
@pytest.mark.parametrize("refused", [True, False])
def test_two_rows_are_refused_exactly_below_pivot_rel_of_the_largest_diagonal(k: int, t: float,
                                                                               refused: bool) -> None:
    """Rows e = (1, 0, 0) and f = (t, h, 0) scaled by 2^k: the second squared pivot is exactly h^2 (4^k), a power of
    four within a factor 2..8 of PIVOT_REL times the largest diagonal entry max(|e|^2, |f|^2) (either row the
    longer one): refused below, solved above."""
    b = (0.3, -0.7, 0.2)
    lo, hi = _straddle(Fraction(PIVOT_REL) * max(Fraction(1), Fraction(t) ** 2))
    d = [Fraction(1), lo if refused else hi]
    E, dmax = _mixed(((1.0, 0.0), (t, 1.0)), d, k)
    _check(E, b, [Fraction(4) ** k * x for x in d], dmax, 1, refused)


@pytest.mark.parametrize("k", [-30, 0, 30])
@pytest.mark.parametrize("T", MIX3)
@pytest.mark.parametrize("q, p", [(q, p) for q in range(3) for p in range(3) if p != q])
@pytest.mark.parametrize("refused", [True, False])
def test_three_rows_are_refused_exactly_below_pivot_rel_of_the_largest_diagonal(
        k: int, T: tuple[tuple[float, ...], ...], q: int, p: int, refused: bool) -> None:
    """Three rows T E (E orthogonal, squared lengths 1 at p, 4^-4 elsewhere, at q a power of four within a factor 2..8
    of PIVOT_REL times the largest diagonal entry of E E^T; any scale 2^k): squared pivot q exactly that power of four,
    refused below, solved above."""
    b = (0.3, -0.7, 0.2)
    d = [Fraction(1, 256)] * 3
    d[p] = Fraction(1)
    d[q] = Fraction(0)
    _, dmax0 = _mixed(T, d, 0)
    lo, hi = _straddle(Fraction(PIVOT_REL) * dmax0)
    d[q] = lo if refused else hi
    E, dmax = _mixed(T, d, k)
    _check(E, b, [Fraction(4) ** k * x for x in d], dmax, q, refused)


@pytest.mark.parametrize("k", SCALES)
def test_more_than_three_rows_are_refused(k: int) -> None:
    """Four or five rows (E E^T singular, v_o = 0 over-determined): refused at any scale."""
    s = 2.0 ** k
    rows = [(s, 0.0, 0.0), (0.0, s, 0.0), (0.0, 0.0, s), (s, s, s), (s, -s, 0.0)]
    assert _gram_solve(rows[:4], (0.3, -0.7, 0.2)) is None
    assert _gram_solve(rows, (0.3, -0.7, 0.2)) is None
