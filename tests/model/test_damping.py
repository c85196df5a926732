"""The one damping check: symmetric positive definite, judged against eigenvalues computed independently."""

from __future__ import annotations

import numpy as np
import pytest

from synth.model.damping import MAX_DAMPING_CONDITION, damping_condition, damping_defect, is_spd


def test_positive_definiteness_agrees_with_the_eigenvalues():
    """On 5,000 random symmetric matrices, damping_defect accepts exactly those whose eigenvalues are all positive
    (ignoring the ones within 1e-9 of singular), and names the eigenvalues of the others."""
    rng = np.random.default_rng(0)
    for _ in range(5000):
        A = rng.normal(size=(3, 3))
        B = A @ A.T - rng.uniform(0, 2) * np.eye(3)
        ev = np.linalg.eigvalsh(B)
        if abs(ev[0]) <= 1e-9 * abs(ev[-1]):
            continue
        defect = damping_defect(B)
        assert (defect is None) == (ev[0] > 0), (B, ev, defect)
        assert is_spd(B) == (ev[0] > 0)
        if defect is not None:
            assert defect.startswith("is not positive definite (eigenvalues")


@pytest.mark.parametrize("scale", [1e-20, 1.0, 1e20])
def test_symmetry_is_judged_relative_to_the_largest_entry(scale):
    """An asymmetry of 1e-13 of the largest entry passes, 1e-11 fails, at every scale of the units."""
    B = np.diag([2.0, 3.0, 4.0]) * scale
    ok, bad = B.copy(), B.copy()
    ok[0, 1] += 4e-13 * scale
    bad[0, 1] += 4e-11 * scale
    assert damping_defect(ok) is None
    assert damping_defect(bad) == "is not symmetric"


def test_non_finite_and_misshapen_arrays_are_refused():
    """NaN, inf and shapes other than 3x3 are named as such."""
    assert damping_defect(np.full((3, 3), np.nan)) == "is not a finite 3x3 array"
    assert damping_defect(np.eye(2)) == "is not a finite 3x3 array"
    B = np.eye(3)
    B[2, 2] = np.inf
    assert damping_defect(B) == "is not a finite 3x3 array"


def test_condition_number_is_the_eigenvalue_ratio():
    """damping_condition is lambda_max / lambda_min (here of a rotated diagonal matrix)."""
    Q, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))
    B = Q @ np.diag([1e-3, 1.0, 1e5]) @ Q.T
    assert damping_condition(B) == pytest.approx(1e8, rel=1e-6)
    assert MAX_DAMPING_CONDITION == 1e8


@pytest.mark.parametrize("where", [(i, j) for i in range(3) for j in range(3)])
@pytest.mark.parametrize("pair", [(0, 1), (0, 2), (1, 2)])
def test_symmetry_tolerance_is_relative_to_the_largest_entry_wherever_it_sits(where, pair):
    """With the largest entry (1e6) at any of the nine places and every other entry of order one, an asymmetry of
    1e-13 of it in any off-diagonal pair passes the symmetry test and one of 1e-11 of it fails."""
    big = 1e6
    B = np.eye(3)
    B[where] = big
    B[where[::-1]] = big  # symmetric to begin with
    i, j = pair
    ok, bad = B.copy(), B.copy()
    ok[i, j] += 1e-13 * big
    bad[i, j] += 1e-11 * big
    assert damping_defect(ok) != "is not symmetric"
    assert damping_defect(bad) == "is not symmetric"


def test_an_asymmetry_of_exactly_the_tolerance_passes():
    """The symmetry test is strict: |b01 - b10| equal to 1e-12 of the largest entry is still symmetric."""
    B = np.eye(3)
    B[0, 1] = 1e-12 * 1.0  # b10 = 0: the difference is the tolerance itself, to the last bit
    assert damping_defect(B) is None


@pytest.mark.parametrize("diag", [(0.0, 1.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 0.0)])
def test_a_singular_positive_semidefinite_matrix_is_not_positive_definite(diag):
    """A zero pivot (an exactly singular, positive semidefinite B at any of the three places) is refused as not
    positive definite, naming its eigenvalues."""
    assert damping_defect(np.diag(diag)) == f"is not positive definite (eigenvalues {sorted(diag)})"


def test_the_defect_names_the_eigenvalues_to_six_decimals():
    """The message lists B's eigenvalues in ascending order, rounded to six decimals."""
    B = np.diag([2.0, -1.23456789, 0.5])
    assert damping_defect(B) == "is not positive definite (eigenvalues [-1.234568, 0.5, 2.0])"


def test_python_integers_of_any_size_are_judged_as_floats():
    """A damping matrix of Python integers (even beyond 64 bits) is checked and conditioned as the same floats."""
    big = 10**30
    B = [[2 * big, 0, 0], [0, big, 0], [0, 0, 4 * big]]
    assert damping_defect(B) is None
    assert damping_condition(B) == pytest.approx(4.0, rel=1e-12)
    indefinite = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]
    assert damping_defect(indefinite) == "is not positive definite (eigenvalues [-1.0, 1.0, 3.0])"
