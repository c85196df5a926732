"""The KKT check every QP backend's answer passes: residuals of hand-solved points, acceptance at its threshold."""

from __future__ import annotations

import numpy as np
import pytest

from synth.commands.qp.build import CommandQP
from synth.commands.qp.kkt import checked, kkt_arrays, kkt_residuals
from synth.errors import SolverError

# min 1/2 |x|^2 - 2 x0  s.t.  x0 <= 1,  x1 = 0.5; by hand: x = (1, 0.5), grad = x + q = (-1, 0.5), so the
# multipliers are lam = (1, -0.5) (the inequality's is >= 0, as it must).
P = np.eye(2)
Q = np.array([-2.0, 0.0])
C = np.array([[1.0, 0.0], [0.0, 1.0]])
BU = np.array([1.0, 0.5])
X = np.array([1.0, 0.5])
LAM = np.array([1.0, -0.5])


def _gap_by_definition(x: np.ndarray, lam: np.ndarray) -> float:
    """The duality gap as the docstring defines it: ``x'Px + q'x + bu' lam``."""
    return float(x @ P @ x + Q @ x + BU @ lam)


def test_hand_solved_point_has_zero_residuals():
    """At the hand-solved optimum with its multipliers every residual is zero."""
    assert kkt_arrays(P, Q, C, BU, 1, X, LAM) == (0.0, 0.0, 0.0)
    qp = CommandQP(P, Q, C[:1], BU[:1], C[1:], BU[1:], [], [np.eye(2)], np.zeros(0))
    assert kkt_residuals(qp, X, LAM) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(("x", "primal"), [
    ((1.2, 0.5), 0.2),   # the inequality x0 <= 1 violated by 0.2
    ((0.8, 0.5), 0.0),   # inside the inequality: no violation
    ((1.0, 0.7), 0.2),   # the equality off by +0.2
    ((1.0, 0.3), 0.2),   # the equality off by -0.2
    ((1.1, 0.2), 0.3),   # both: the largest
])
def test_primal_residual_is_the_largest_constraint_violation(x, primal):
    """The primal residual is max(0, Gx - h, |Ax - b|) (equalities count in both directions)."""
    x = np.array(x)
    assert kkt_arrays(P, Q, C, BU, 1, x, None) == pytest.approx((primal, 0.0, 0.0), abs=1e-15)
    assert kkt_arrays(P, Q, C, BU, 1, x, LAM)[0] == pytest.approx(primal, abs=1e-15)


@pytest.mark.parametrize(("x", "lam", "dual"), [
    ((0.9, 0.5), (1.0, -0.5), 0.1),    # grad = (-0.1, 0)
    ((1.0, 0.5), (1.3, -0.5), 0.3),    # grad = (0.3, 0)
    ((1.0, 0.5), (1.0, -0.9), 0.4),    # grad = (0, -0.4)
    ((1.0, 0.75), (1.0, -0.5), 0.25),  # grad = (0, 0.25)
])
def test_dual_residual_and_gap_of_perturbed_points(x, lam, dual):
    """The dual residual is |Px + q + C' lam|_inf and the gap is x'Px + q'x + bu' lam, for points off the
    optimum; the stacked form [P; C; q'] gives the same numbers."""
    x, lam = np.array(x), np.array(lam)
    pr, dr, gap = kkt_arrays(P, Q, C, BU, 1, x, lam)
    assert dr == pytest.approx(dual, abs=1e-15)
    assert gap == pytest.approx(_gap_by_definition(x, lam), abs=1e-15)
    PCq = np.vstack((P, C, Q[None, :]))
    assert kkt_arrays(P, Q, C, BU, 1, x, lam, PCq) == pytest.approx((pr, dr, gap), abs=1e-15)


def test_zero_right_hand_side_is_the_default():
    """``bu = None`` means ``C x <= 0`` and ``= 0``."""
    x = np.array([0.25, -0.5])
    assert kkt_arrays(P, Q, C, None, 1, x, None)[0] == pytest.approx(0.5)
    assert kkt_arrays(P, Q, C, None, 2, x, None)[0] == pytest.approx(0.25)


# scale of the acceptance test: max(1, scale, |x|_inf) = 5 here, from the most negative entry of x; the primal
# residual's own scale max(1, pscale) is 5 too
SCALE_ARGS = {"scale": 2.0, "xl": [-5.0, 1.0, 3.0]}
PSCALE = 5.0
TOL = 1e-6


@pytest.mark.parametrize(("res", "ok"), [
    ((0.99 * 5 * TOL, 0.0, 0.0), True),
    ((1.01 * 5 * TOL, 0.0, 0.0), False),
    ((0.0, 0.99 * 50 * TOL, 0.0), True),
    ((0.0, 1.01 * 50 * TOL, 0.0), False),
    ((0.0, 0.0, 0.99 * 250 * TOL), True),
    ((0.0, 0.0, 1.01 * 250 * TOL), False),
    ((0.0, 0.0, -0.99 * 250 * TOL), True),
    ((0.0, 0.0, -1.01 * 250 * TOL), False),
])
def test_kkt_acceptance_on_both_sides_of_its_threshold(res, ok):
    """A solution is accepted when primal <= tol max(1, pscale), dual <= 10 tol s and |gap| <= 10 tol s^2, with
    s = max(1, scale, |x|_inf); just past any of them it is a SolverError naming the residuals."""
    if ok:
        info = checked("daqp", res, SCALE_ARGS["scale"], SCALE_ARGS["xl"], 0.5, 7, TOL, None, pscale=PSCALE)
        assert (info.name, info.status, info.primal_residual, info.dual_residual, info.duality_gap,
                info.solve_time, info.iterations) == ("daqp", "optimal", *res, 0.5, 7)
    else:
        with pytest.raises(SolverError, match=r"inaccurate solution: .*tolerance 1e-06 x 5\b"):
            checked("daqp", res, SCALE_ARGS["scale"], SCALE_ARGS["xl"], 0.5, 7, TOL, None, pscale=PSCALE)


@pytest.mark.parametrize(("scale", "xl", "s"), [(0.1, [0.2, -0.3], 1.0), (4.0, [0.2, -0.3], 4.0),
                                                  (0.1, [6.0, -0.3], 6.0), (0.1, [0.2, -7.0], 7.0)])
def test_kkt_dual_scale_is_the_largest_of_one_the_problem_and_the_solution(scale, xl, s):
    """The dual residual is judged against max(1, scale, max x, -min x) (10 tol times it)."""
    checked("x", (0.0, 0.99 * 10 * TOL * s, 0.0), scale, xl, 0.0, None, TOL, None, pscale=0.0)
    with pytest.raises(SolverError):
        checked("x", (0.0, 1.01 * 10 * TOL * s, 0.0), scale, xl, 0.0, None, TOL, None, pscale=0.0)


@pytest.mark.parametrize(("pscale", "s"), [(0.0, 1.0), (0.5, 1.0), (3.0, 3.0)])
def test_kkt_primal_scale_is_the_constraints_own_not_the_cost(pscale, s):
    """The primal residual is judged against max(1, pscale) alone: neither a huge cost scale (|q| = 3e12) nor a
    large solution entry widens it."""
    for scale, xl in ((3e12, [0.5, -0.5]), (0.1, [40.0, -0.3])):
        checked("x", (0.99 * TOL * s, 0.0, 0.0), scale, xl, 0.0, None, TOL, None, pscale=pscale)
        with pytest.raises(SolverError):
            checked("x", (1.01 * TOL * s, 0.0, 0.0), scale, xl, 0.0, None, TOL, None, pscale=pscale)


@pytest.mark.parametrize("res", [(5 * TOL, 0.0, 0.0), (0.0, 50 * TOL, 0.0), (0.0, 0.0, 250 * TOL),
                                 (0.0, 0.0, -250 * TOL)])
def test_kkt_residual_exactly_at_its_threshold_is_accepted(res):
    """The acceptance bounds are inclusive: a residual equal to its bound (tol s, 10 tol s, 10 tol s^2) passes."""
    info = checked("daqp", res, SCALE_ARGS["scale"], SCALE_ARGS["xl"], 0.5, 7, TOL, None, pscale=PSCALE)
    assert info.status == "optimal"


def test_rejected_solution_names_its_backend_and_keeps_the_problem():
    """The SolverError of an inaccurate solution carries the backend's name and the problem data it was given."""
    problem = {"P": P, "q": Q}
    with pytest.raises(SolverError) as exc:
        checked("osqp", (1.0, 0.0, 0.0), 1.0, [0.0], 0.0, None, TOL, problem, pscale=1.0)
    assert exc.value.solver == "osqp"
    assert exc.value.problem is problem


@pytest.mark.parametrize(("x", "primal"), [((1.0, 0.5), 0.0), ((1.3, 0.5), 0.3), ((1.0, 0.1), 0.4)])
def test_equality_only_problem_has_the_largest_equality_violation_as_primal_residual(x, primal):
    """With no inequality rows (mi = 0: both rows are equalities x = (1, 0.5)) the primal residual is |Cx - bu|_inf."""
    assert kkt_arrays(P, Q, C, BU, 0, np.array(x), None) == pytest.approx((primal, 0.0, 0.0), abs=1e-15)
