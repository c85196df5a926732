"""The KKT certificate of a QP answer on box-constrained QPs solved by hand: at the analytic optimum every residual
vanishes, and points (or multipliers) moved off it by less or more than the tolerance are accepted or refused.

``min 1/2 x'Px + q'x`` with ``P = diag(p)``, ``q = -p a`` (unconstrained minimiser ``a``), rows ``x_i <= u_i`` then
``-x_i <= -l_i`` (``mi = 2n``), and equalities ``x_j = c_j`` on some variables. By hand: ``x_i = clip(a_i, l_i, u_i)``
(``c_j`` for the fixed ones); stationarity ``p_i x_i + q_i + lam_u_i - lam_l_i + lam_e_j = 0`` gives
``lam_u = p (a - u) > 0`` on an active upper bound, ``lam_l = p (l - a) > 0`` on an active lower bound and
``lam_e = p (a - c)`` on a fixed variable. All numbers are dyadic, so the optimum's residuals are exactly zero.
Both ways the residuals are reduced (lists for a few rows, numpy above ``_MANY_ROWS``) are exercised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from synth.commands.qp.build import CommandQP
from synth.commands.qp.kkt import _MANY_ROWS, checked, kkt_arrays, kkt_residuals, primal_scale
from synth.errors import SolverError

TOL = 1e-6


@dataclass
class BoxQP:
    """A box-constrained QP with its hand-computed optimum ``x`` and multipliers ``lam`` (rows of ``C = [G; A]``)."""

    P: np.ndarray
    q: np.ndarray
    G: np.ndarray
    h: np.ndarray
    A: np.ndarray
    b: np.ndarray
    x: np.ndarray
    lam: np.ndarray

    @property
    def C(self) -> np.ndarray:
        """The stacked rows [G; A]."""
        return np.vstack((self.G, self.A))

    @property
    def bu(self) -> np.ndarray:
        """The stacked right-hand side [h; b]."""
        return np.concatenate((self.h, self.b))

    @property
    def mi(self) -> int:
        """The number of inequality rows."""
        return int(self.G.shape[0])

    @property
    def PCq(self) -> np.ndarray:
        """[P; C; q'] in one array."""
        return np.vstack((self.P, self.C, self.q[None, :]))

    def sc(self, x: np.ndarray) -> float:
        """The scale residuals are judged against: max(1, |q|_inf, |h|_inf, |x|_inf)."""
        return max(1.0, float(np.abs(self.q).max()), float(np.abs(self.h).max()), float(np.abs(x).max()))

    def command_qp(self) -> CommandQP:
        """The same QP as a CommandQP (qpsolvers' form)."""
        return CommandQP(self.P, self.q, self.G, self.h, self.A, self.b, [], [np.eye(self.P.shape[0])],
                         np.zeros(0))


def box_qp(p: np.ndarray, a: np.ndarray, lo: np.ndarray, up: np.ndarray, fixed: dict[int, float]) -> BoxQP:
    """The QP of the module docstring; ``fixed`` maps a variable to its equality value (strictly inside its box)."""
    n = len(p)
    x = np.clip(a, lo, up)
    lam_u = np.where(a > up, p * (a - up), 0.0)
    lam_l = np.where(a < lo, p * (lo - a), 0.0)
    idx = sorted(fixed)
    A = np.eye(n)[idx] if idx else np.zeros((0, n))
    b = np.array([fixed[j] for j in idx])
    lam_e = np.zeros(len(idx))
    for k, j in enumerate(idx):
        c = fixed[j]
        assert lo[j] < c < up[j]
        x[j], lam_u[j], lam_l[j], lam_e[k] = c, 0.0, 0.0, p[j] * (a[j] - c)
    G = np.vstack((np.eye(n), -np.eye(n)))
    h = np.concatenate((up, -lo))
    qp = BoxQP(np.diag(p), -p * a, G, h, A, b, x, np.concatenate((lam_u, lam_l, lam_e)))
    # the hand solution really is a KKT point: stationarity, feasibility, sign and complementarity
    assert np.array_equal(qp.P @ x + qp.q + qp.lam @ qp.C, np.zeros(n))
    assert (G @ x <= h).all() and np.array_equal(A @ x, b) and (qp.lam[:2 * n] >= 0).all()
    assert np.array_equal(qp.lam[:2 * n] * (G @ x - h), np.zeros(2 * n))
    return qp


def pattern_qp(n: int, n_fixed: int) -> BoxQP:
    """Every third variable pushed past its upper bound, every third past its lower one, the rest inside; the last
    ``n_fixed`` variables fixed by an equality at -0.25. ``p`` cycles 1, 2, 3 (so |q|_inf = 3)."""
    i = np.arange(n)
    p = 1.0 + i % 3
    a = np.array([1.0, -1.5, 0.25])[i % 3]
    return box_qp(p, a, np.full(n, -1.0), np.full(n, 0.5), {j: -0.25 for j in range(n - n_fixed, n)})


SMALL = pattern_qp(4, 1)    # 9 rows: the residuals are reduced on lists
LARGE = pattern_qp(60, 3)   # 123 rows: with numpy
SIZES = pytest.mark.parametrize("qp", [SMALL, LARGE], ids=["few-rows", "many-rows"])


def test_the_two_sizes_take_both_reductions() -> None:
    """The small QP is below the row count where the reductions switch to numpy, the large one above it."""
    assert SMALL.C.shape[0] <= _MANY_ROWS < LARGE.C.shape[0]


def _primal_by_definition(qp: BoxQP, x: np.ndarray) -> float:
    """max(0, G x - h, |A x - b|), row by row."""
    ineq = [math.fsum(qp.G[i] * x) - qp.h[i] for i in range(qp.G.shape[0])]
    eq = [abs(math.fsum(qp.A[j] * x) - qp.b[j]) for j in range(qp.A.shape[0])]
    return max([0.0, *ineq, *eq])


def _dual_by_definition(qp: BoxQP, x: np.ndarray, lam: np.ndarray) -> float:
    """|P x + q + C' lam|_inf, component by component."""
    C = qp.C
    return max(abs(math.fsum([*(qp.P[k] * x), qp.q[k], *(C[:, k] * lam)])) for k in range(len(x)))


def _gap_by_definition(qp: BoxQP, x: np.ndarray, lam: np.ndarray) -> float:
    """The duality gap x'Px + q'x + bu' lam (that of the QP's Lagrangian dual)."""
    return math.fsum([*(x * (qp.P @ x)), *(qp.q * x), *(qp.bu * lam)])


@pytest.mark.parametrize("qp", [SMALL, LARGE, pattern_qp(120, 0), pattern_qp(4, 0)],
                         ids=["few-rows", "many-rows", "many-inequalities-only", "few-inequalities-only"])
def test_the_analytic_optimum_has_zero_residuals_and_is_accepted(qp: BoxQP) -> None:
    """At the hand-solved optimum and its multipliers the primal, dual residuals and the gap are zero (also through
    the stacked [P; C; q'] and through the CommandQP form), and the check accepts it."""
    res = kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, qp.x, qp.lam)
    assert res == pytest.approx((0.0, 0.0, 0.0), abs=1e-14)
    assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, qp.x, qp.lam, qp.PCq) == pytest.approx(res, abs=1e-14)
    assert kkt_residuals(qp.command_qp(), qp.x, qp.lam) == pytest.approx(res, abs=1e-14)
    assert kkt_residuals(qp.command_qp(), qp.x, None) == (0.0, 0.0, 0.0)
    info = checked("t", res, qp.command_qp().scale, qp.x.tolist(), 0.0, None, TOL, None,
                   pscale=primal_scale(qp.C, qp.bu, qp.x.tolist()))
    assert info.status == "optimal"


def _fixed_only(n: int) -> BoxQP:
    """Only equality rows (mi = 0): x = c, lam = -(P c + q) = p (a - c)."""
    i = np.arange(n)
    p = 1.0 + i % 3
    c = np.array([0.5, -0.25, 0.75])[i % 3]
    a = np.array([1.0, 0.25, -2.0])[i % 3]
    A = np.eye(n)
    return BoxQP(np.diag(p), -p * a, np.zeros((0, n)), np.zeros(0), A, c, c.copy(), p * (a - c))


@pytest.mark.parametrize("n", [3, 110])
def test_equality_only_qp_residuals_are_the_equality_violation(n: int) -> None:
    """With no inequality rows the optimum x = c has zero residuals, and a point off it by d has primal residual
    |d| (equalities count in both directions), on both reductions."""
    qp = _fixed_only(n)
    assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, 0, qp.x, qp.lam) == pytest.approx((0.0, 0.0, 0.0), abs=1e-14)
    assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, 0, qp.x, None) == (0.0, 0.0, 0.0)
    assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, 0, qp.x, qp.lam, qp.PCq) == pytest.approx((0.0, 0.0, 0.0), abs=1e-14)
    for d in (0.125, -0.375):
        x = qp.x.copy()
        x[1] += d
        assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, 0, x, None)[0] == abs(d)


@SIZES
@pytest.mark.parametrize(("var", "d", "violation"), [
    (0, 0.125, 0.125),      # past an active upper bound (x_0 = u_0 = 0.5)
    (1, -0.25, 0.25),       # past an active lower bound (x_1 = l_1 = -1)
    (2, 0.375, 0.125),      # an interior variable (x_2 = 0.25), past its upper bound 0.5
    (2, -0.125, 0.0),       # an interior variable, still inside its box
    (-1, 0.0625, 0.0625),   # a fixed variable, off its equality upward
    (-1, -0.1875, 0.1875),  # ... and downward
])
def test_primal_residual_is_the_largest_constraint_violation(qp: BoxQP, var: int, d: float, violation: float) -> None:
    """The primal residual of a moved point is max(0, Gx - h, |Ax - b|), computed row by row, with or without
    multipliers."""
    x = qp.x.copy()
    x[var] += d
    expected = _primal_by_definition(qp, x)
    assert expected == violation
    assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, x, None) == (expected, 0.0, 0.0)
    assert kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, x, qp.lam)[0] == expected
    assert kkt_residuals(qp.command_qp(), x, qp.lam)[0] == expected


@SIZES
@pytest.mark.parametrize("stacked", [False, True])
def test_dual_residual_and_gap_of_a_point_and_multipliers_off_the_optimum(qp: BoxQP, stacked: bool) -> None:
    """For x and lam both moved off the optimum the dual residual is |Px + q + C' lam|_inf and the gap
    x'Px + q'x + bu' lam, as computed term by term."""
    rng = np.random.default_rng(7)
    x = qp.x + rng.uniform(-0.1, 0.1, qp.x.shape)
    lam = qp.lam + rng.uniform(0.0, 0.2, qp.lam.shape)
    pr, dr, gap = kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, x, lam, qp.PCq if stacked else None)
    assert pr == pytest.approx(_primal_by_definition(qp, x), rel=1e-15, abs=1e-15)
    assert dr == pytest.approx(_dual_by_definition(qp, x, lam), rel=1e-12)
    assert gap == pytest.approx(_gap_by_definition(qp, x, lam), rel=1e-12, abs=1e-12)
    assert dr > 0.01 and abs(gap) > 0.01  # far from a KKT point: neither vanishes


def _accepts(qp: BoxQP, x: np.ndarray, lam: np.ndarray | None) -> bool:
    res = kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, x, lam)
    try:
        checked("t", res, qp.command_qp().scale, x.tolist(), 0.0, None, TOL, None,
                pscale=primal_scale(qp.C, qp.bu, x.tolist()))
    except SolverError:
        return False
    return True


@SIZES
@pytest.mark.parametrize("with_multipliers", [True, False])
@pytest.mark.parametrize(("factor", "ok"), [(0.5, True), (2.0, False)])
def test_a_point_pushed_past_an_active_bound_is_accepted_within_tolerance_only(
        qp: BoxQP, with_multipliers: bool, factor: float, ok: bool) -> None:
    """Moving x_0 past its active upper bound by d violates it by d (primal residual d; with the optimum's
    multipliers the dual residual is p_0 d = d and the gap d^2, both far inside their bounds): accepted for
    d = tol s_p / 2, refused for d = 2 tol s_p (s_p = max(1, |[h; b]|, |C|_max |x|), the primal scale); without
    multipliers only x is judged."""
    s = qp.sc(qp.x)
    ps = max(1.0, primal_scale(qp.C, qp.bu, qp.x.tolist()))  # the primal residual's own scale
    d = factor * TOL * ps
    x = qp.x.copy()
    x[0] += d
    assert qp.sc(x) == s == 3.0
    assert max(1.0, primal_scale(qp.C, qp.bu, x.tolist())) == pytest.approx(ps, rel=1e-9)
    assert _primal_by_definition(qp, x) == pytest.approx(d, rel=1e-9)
    assert _dual_by_definition(qp, x, qp.lam) == pytest.approx(d, rel=1e-9)
    assert _accepts(qp, x, qp.lam if with_multipliers else None) is ok


@SIZES
@pytest.mark.parametrize(("factor", "ok"), [(5.0, True), (20.0, False)])
def test_multipliers_off_stationarity_are_accepted_within_ten_tolerances_only(
        qp: BoxQP, factor: float, ok: bool) -> None:
    """Raising the multiplier of x_0's active bound by e leaves x optimal and feasible but breaks stationarity by e
    (dual residual e, gap x_0 e = e / 2 within its bound 10 tol s^2): accepted for e = 5 tol s, refused for
    e = 20 tol s (the dual bound is 10 tol s)."""
    s = qp.sc(qp.x)
    e = factor * TOL * s
    lam = qp.lam.copy()
    lam[0] += e
    assert _dual_by_definition(qp, qp.x, lam) == pytest.approx(e, rel=1e-9)
    assert abs(_gap_by_definition(qp, qp.x, lam)) <= 10 * TOL * s * s
    assert _accepts(qp, qp.x, lam) is ok


def _loose_qp(n: int) -> BoxQP:
    """With p = 1/8, a = 8 (q = -1) against u = 0: every x_i = 0 on its upper bound with multiplier 1, and s = 1."""
    return box_qp(np.full(n, 0.125), np.full(n, 8.0), np.full(n, -1.0), np.zeros(n), {})


@pytest.mark.parametrize("n", [4, 60])
@pytest.mark.parametrize(("factor", "ok"), [(5.0, True), (20.0, False)])
def test_a_feasible_point_off_complementarity_is_accepted_within_the_gap_tolerance_only(
        n: int, factor: float, ok: bool) -> None:
    """Moving x_0 inside its box by d while its bound keeps multiplier 1 is feasible (primal 0), nearly stationary
    (dual p d = d / 8) but not complementary: the gap is d + d^2 / 8. Accepted for d = 5 tol, refused for
    d = 20 tol (the gap bound is 10 tol s^2 with s = 1)."""
    qp = _loose_qp(n)
    d = factor * TOL
    x = qp.x.copy()
    x[0] -= d
    assert qp.sc(x) == 1.0
    res = kkt_arrays(qp.P, qp.q, qp.C, qp.bu, qp.mi, x, qp.lam)
    assert res == pytest.approx((0.0, d / 8, d + d * d / 8), rel=1e-9)
    assert res[2] == pytest.approx(_gap_by_definition(qp, x, qp.lam), rel=1e-12)
    assert _accepts(qp, x, qp.lam) is ok


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_solution_with_a_non_finite_component_is_never_accepted(bad: float) -> None:
    """A NaN or infinite component of x is refused with a SolverError naming the solution, though its residuals
    without multipliers (those of a backend that returns none) pass: max(0, NaN) is 0 and an infinite |x| makes the
    relative tolerance infinite. The same point with finite components is accepted."""
    x = [0.5, bad, -0.25]
    with np.errstate(all="ignore"):
        res = kkt_arrays(np.eye(3), np.zeros(3), np.eye(3), None, 3, np.array(x), None)
    assert res[1:] == (0.0, 0.0)
    with pytest.raises(SolverError, match="non-finite solution"):
        checked("t", res, 1.0, x, 0.0, None, TOL, None, pscale=1.0)
    info = checked("t", (0.0, 0.0, 0.0), 1.0, [0.5, 0.0, -0.25], 0.0, None, TOL, None, pscale=1.0)
    assert info.status == "optimal"
