"""The daqp backend (:mod:`synth.commands.qp.backends.daqp_`) on small QPs solved by hand.

``min 1/2 x'Px + q'x`` s.t. ``bl <= C x <= bu`` (the ``mi`` inequality rows first, then equalities). Expected
values come from the QPs' analytic optima, from their KKT conditions, from daqp's documented exit flags
(1 optimal, -1 infeasible, -3 unbounded, -5 Hessian not positive definite, -6 over-determined equalities) and from
other qpsolvers backends; the info fields from a stopwatch around the call and from daqp's own report.
"""

from __future__ import annotations

import math
import time
from typing import Any

import daqp
import numpy as np
import pytest
import qpsolvers
import scipy.sparse as sp

from synth.commands.qp.backends.daqp_ import solve, solve_stacked
from synth.commands.qp.build import CommandQP
from synth.commands.result import SolverInfo
from synth.errors import SolverError

Arr = np.ndarray[Any, np.dtype[np.float64]]
INF = 1e30  # daqp's infinity: the lower bound of an inequality row


class Tag:
    """A stand-in for the problem data that errors carry (compared by identity)."""


def _sense(mi: int, me: int) -> np.ndarray[Any, np.dtype[np.intc]]:
    return np.array([0] * mi + [5] * me, dtype=np.intc)


def _stacked(G: list[list[float]], h: list[float], A: list[list[float]], b: list[float],
             n: int) -> tuple[Arr, Arr, Arr, np.ndarray[Any, np.dtype[np.intc]], int]:
    """``C = [G; A]``, ``bu = [h; b]``, ``bl = [-inf; b]``, ``sense`` and ``mi``, built here (not by synth)."""
    C = np.array(G + A, dtype=float).reshape(len(G) + len(A), n)
    bu = np.array(h + b, dtype=float)
    bl = np.array([-INF] * len(h) + b, dtype=float)
    return C, bu, bl, _sense(len(G), len(A)), len(G)


def _command_qp(P: list[list[float]], q: list[float], G: list[list[float]], h: list[float],
                A: list[list[float]], b: list[float]) -> CommandQP:
    n = len(q)
    return CommandQP(np.array(P, dtype=float), np.array(q, dtype=float),
                     np.array(G, dtype=float).reshape(len(G), n), np.array(h, dtype=float),
                     np.array(A, dtype=float).reshape(len(A), n), np.array(b, dtype=float), [], [], np.zeros(0))


def _timed(*args: Any, **kw: Any) -> tuple[tuple[Arr | None, list[float] | None, SolverInfo], float]:
    t0 = time.perf_counter()
    got = solve_stacked(*args, **kw)
    return got, time.perf_counter() - t0


def _daqp_iterations(P: Arr, q: Arr, C: Arr, bu: Arr, bl: Arr, sense: np.ndarray[Any, np.dtype[np.intc]]) -> int:
    """The iteration count daqp reports for the same data (daqp is deterministic)."""
    return int(daqp.solve(P, q, C, bu, bl, sense)[3]["iterations"])


def _assert_timing(info: SolverInfo, wall: float) -> None:
    assert isinstance(info.solve_time, float)
    assert 0.0 <= info.solve_time <= wall


# --- optimal answers -------------------------------------------------------------------------------------------


def test_single_active_inequality_gives_the_projection_and_a_timed_counted_solve() -> None:
    """The QP min 1/2|x - (2,2)|^2 s.t. x0 + x1 <= 1: x = (1/2, 1/2) (lam = 3/2); the info is daqp's optimal
    answer, with daqp's iteration count and a solve time inside a stopwatch around the call."""
    P, q = np.eye(2), np.array([-2.0, -2.0])
    C, bu, bl, sense, mi = _stacked([[1.0, 1.0]], [1.0], [], [], 2)
    tag = Tag()
    (x, xl, info), wall = _timed(P, q, C, bu, bl, sense, mi, 2.0, 1e-9, tag)
    assert x is not None and xl is not None
    assert np.allclose(x, [0.5, 0.5], atol=1e-12, rtol=0)
    assert xl == x.tolist()
    assert info.name == "daqp" and info.status == "optimal"
    assert info.primal_residual <= 1e-12 and info.dual_residual <= 1e-12 and abs(info.duality_gap) <= 1e-12
    _assert_timing(info, wall)
    assert isinstance(info.iterations, int) and info.iterations >= 1
    assert info.iterations == _daqp_iterations(P, q, C, bu, bl, sense)


def test_box_qp_through_a_command_qp_is_the_clipped_unconstrained_minimum() -> None:
    """The QP min 1/2 x'diag(2,1)x + q'x over the box |x_i| <= 1, unconstrained minimiser (2, -1/2): x = (1, -1/2)."""
    qp = _command_qp([[2.0, 0.0], [0.0, 1.0]], [-4.0, 0.5], [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]],
                     [1.0, 1.0, 1.0, 1.0], [], [])
    t0 = time.perf_counter()
    x, info = solve(qp, 1e-9)
    wall = time.perf_counter() - t0
    assert x is not None
    assert np.allclose(x, [1.0, -0.5], atol=1e-12, rtol=0)
    assert info.name == "daqp" and info.status == "optimal"
    _assert_timing(info, wall)
    assert isinstance(info.iterations, int) and info.iterations >= 1


def test_an_equality_row_holds_with_either_sign_of_its_multiplier() -> None:
    """The QP min 1/2|x|^2 + q0 x0 s.t. x0 + x1 = 1 (an equality row) and x1 <= 5 (inactive): x = (3/2, -1/2) for
    q0 = -2 (multiplier +1/2), x = (-1/2, 3/2) for q0 = +2 (multiplier -3/2, from x + q + lam (1, 1) = 0)."""
    for q0, want in ((-2.0, [1.5, -0.5]), (2.0, [-0.5, 1.5])):
        qp = _command_qp([[1.0, 0.0], [0.0, 1.0]], [q0, 0.0], [[0.0, 1.0]], [5.0], [[1.0, 1.0]], [1.0])
        x, info = solve(qp, 1e-9)
        assert x is not None
        assert np.allclose(x, want, atol=1e-12, rtol=0)
        assert info.status == "optimal" and info.primal_residual <= 1e-12


def test_zero_right_hand_sides_give_the_same_answer_with_or_without_the_shortcut() -> None:
    """The QP min 1/2|x - (1,-3)|^2 s.t. x0 + x1 <= 0, x0 - x1 = 0 (all right-hand sides zero): x = (-1, -1) (the
    inequality inactive), the same with ``zero_rhs`` and with the ``[P; C; q']`` product as without them."""
    P, q = np.eye(2), np.array([-1.0, 3.0])
    C, bu, bl, sense, mi = _stacked([[1.0, 1.0]], [0.0], [[1.0, -1.0]], [0.0], 2)
    PCq = np.vstack([P, C, q[None, :]])
    got = [solve_stacked(P, q, C, bu, bl, sense, mi, 3.0, 1e-9, None, pcq, zr)
           for pcq in (None, PCq) for zr in (False, True)]
    for x, xl, info in got:
        assert x is not None and xl is not None
        assert np.allclose(x, [-1.0, -1.0], atol=1e-12, rtol=0)
        assert info.status == "optimal" and info.primal_residual <= 1e-12 and info.dual_residual <= 1e-12


@pytest.mark.parametrize("other", [s for s in ("clarabel", "osqp") if s in qpsolvers.available_solvers])
def test_agrees_with_other_qpsolvers_backends(other: str) -> None:
    """A QP with two active inequalities, one inactive and one equality: daqp's x is the other backends' x up to
    their tolerance."""
    P = [[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]]
    q = [-8.0, -3.0, 1.0]
    G, h = [[1.0, 1.0, 0.0], [1.0, -1.0, 1.0], [0.0, 0.0, -1.0]], [1.0, 0.3, 10.0]
    A, b = [[1.0, 2.0, 3.0]], [0.5]
    x, info = solve(_command_qp(P, q, G, h, A, b), 1e-9)
    assert x is not None and info.status == "optimal"
    kw: dict[str, Any] = {"eps_abs": 1e-10, "eps_rel": 1e-10, "polishing": True,
                            "raise_error": False} if other == "osqp" else {}
    csc = sp.csc_matrix
    y = qpsolvers.solve_qp(csc(np.array(P)), np.array(q), csc(np.array(G)), np.array(h), csc(np.array(A)),
                           np.array(b), solver=other, **kw)
    assert y is not None
    assert np.allclose(x, y, atol=1e-6, rtol=0)


# --- infeasible QPs: an answer, not an error -------------------------------------------------------------------


def test_infeasible_inequalities_give_no_x_and_an_infeasible_info() -> None:
    """x0 <= -1 and x0 >= 1 cannot both hold: (None, None, info) with status infeasible, NaN residuals, daqp's
    iteration count and a solve time inside a stopwatch around the call."""
    P, q = np.eye(2), np.zeros(2)
    C, bu, bl, sense, mi = _stacked([[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0], [], [], 2)
    (x, xl, info), wall = _timed(P, q, C, bu, bl, sense, mi, 1.0, 1e-6, Tag())
    assert x is None and xl is None
    assert info.name == "daqp" and info.status == "infeasible"
    assert math.isnan(info.primal_residual) and math.isnan(info.dual_residual) and math.isnan(info.duality_gap)
    _assert_timing(info, wall)
    assert isinstance(info.iterations, int) and info.iterations >= 1
    assert info.iterations == _daqp_iterations(P, q, C, bu, bl, sense)


def test_an_equality_row_0_x_equal_1_makes_the_qp_infeasible() -> None:
    """The equality 0'x = 1 has no solution: the QP is reported infeasible (x None), directly and as a CommandQP."""
    P, q = np.eye(2), np.array([1.0, -1.0])
    C, bu, bl, sense, mi = _stacked([[1.0, 0.0]], [5.0], [[0.0, 0.0]], [1.0], 2)
    x, xl, info = solve_stacked(P, q, C, bu, bl, sense, mi, 5.0, 1e-6, Tag())
    assert x is None and xl is None and info.status == "infeasible"
    x2, info2 = solve(_command_qp([[1.0, 0.0], [0.0, 1.0]], [1.0, -1.0], [[1.0, 0.0]], [5.0], [[0.0, 0.0]], [1.0]),
                      1e-6)
    assert x2 is None and info2.name == "daqp" and info2.status == "infeasible"


def test_contradictory_equalities_are_reported_as_over_determined() -> None:
    """x0 = 1 and x0 = 2 (in either order): daqp's exit flag -6 (the equalities over-determine the problem), a
    SolverError naming daqp, not an inaccurate answer."""
    for b in ([1.0, 2.0], [2.0, 1.0]):
        P, q = np.eye(2), np.zeros(2)
        C, bu, bl, sense, mi = _stacked([], [], [[1.0, 0.0], [1.0, 0.0]], b, 2)
        with pytest.raises(SolverError) as ei:
            solve_stacked(P, q, C, bu, bl, sense, mi, 2.0, 1e-6, Tag())
        assert ei.value.solver == "daqp" and ei.value.status.startswith("exit flag -6: ")
        with pytest.raises(SolverError) as ej:
            solve(_command_qp([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], [], [], [[1.0, 0.0], [1.0, 0.0]], b), 1e-6)
        assert ej.value.status.startswith("exit flag -6: ")


# --- daqp failures and exceptions: SolverError naming daqp, with the problem attached ---------------------------


FAILURES = [  # (P, q, exit flag, words of daqp's documented meaning)
    ([[-1.0, 0.0], [0.0, -1.0]], [0.0, 0.0], -5, "not positive definite"),
    ([[1.0, 0.0], [0.0, -1.0]], [0.0, 0.0], -5, "not positive definite"),
    ([[0.0, 0.0], [0.0, 0.0]], [1.0, 1.0], -3, "unbounded"),
]


@pytest.mark.parametrize(("P", "q", "flag", "words"), FAILURES)
def test_daqp_failure_flags_raise_solver_error_with_their_meaning(P: list[list[float]], q: list[float], flag: int,
                                                                  words: str) -> None:
    """A concave or indefinite Hessian (-5) and a linear objective unbounded below x0 <= 1 (-3) are daqp failures:
    a SolverError naming daqp, stating the exit flag and its meaning, with the problem attached."""
    C, bu, bl, sense, mi = _stacked([[1.0, 0.0]], [1.0], [], [], 2)
    tag = Tag()
    with pytest.raises(SolverError) as ei:
        solve_stacked(np.array(P), np.array(q), C, bu, bl, sense, mi, 1.0, 1e-6, tag)
    e = ei.value
    assert e.solver == "daqp" and e.problem is tag
    assert e.status.startswith(f"exit flag {flag}: ") and words in e.status
    qp = _command_qp(P, q, [[1.0, 0.0]], [1.0], [], [])
    with pytest.raises(SolverError) as ej:
        solve(qp, 1e-6)
    assert ej.value.solver == "daqp" and ej.value.problem is qp and words in ej.value.status


def test_an_exception_inside_daqp_becomes_a_chained_solver_error() -> None:
    """A read-only Hessian makes daqp raise (its buffers must be writable): a SolverError naming daqp, its status
    naming the exception, the problem attached and the exception chained."""
    P, q = np.eye(2), np.zeros(2)
    P.setflags(write=False)
    C, bu, bl, sense, mi = _stacked([[1.0, 0.0]], [1.0], [], [], 2)
    tag = Tag()
    with pytest.raises(SolverError) as ei:
        solve_stacked(P, q, C, bu, bl, sense, mi, 1.0, 1e-6, tag)
    e = ei.value
    cause = e.__cause__
    assert isinstance(cause, Exception) and not isinstance(cause, SolverError)
    assert e.solver == "daqp" and e.problem is tag
    assert isinstance(e.status, str) and e.status == f"raised {type(cause).__name__}: {cause}"
    assert type(cause).__name__ != "NoneType"


# --- the KKT check of daqp's answer: both sides of the tolerance ------------------------------------------------


def test_a_violation_daqp_tolerates_is_judged_by_the_tolerance() -> None:
    """The QP min 1/2|x - (1,0)|^2 s.t. x0 <= 1 - 5e-7: daqp (primal tolerance 1e-6) keeps the row inactive and returns
    x = (1, 0), violating it by d = x0 - bu = 5e-7 (the primal residual); at scale 1 tol = 1e-6 accepts it,
    tol = 4e-7 refuses it with a SolverError naming daqp, the problem attached."""
    P, q = np.eye(2), np.array([-1.0, 0.0])
    C, bu, bl, sense, mi = _stacked([[1.0, 0.0]], [1.0 - 5e-7], [], [], 2)
    x, _, info = solve_stacked(P, q, C, bu, bl, sense, mi, 1.0, 1e-6, Tag())
    assert x is not None and x[0] == 1.0
    d = float(x[0] - bu[0])
    assert 4e-7 < d < 1e-6
    assert info.status == "optimal" and info.primal_residual == pytest.approx(d, rel=1e-12, abs=0)
    tag = Tag()
    with pytest.raises(SolverError) as ei:
        solve_stacked(P, q, C, bu, bl, sense, mi, 1.0, 4e-7, tag)
    assert ei.value.solver == "daqp" and ei.value.problem is tag and "inaccurate" in ei.value.status
    qp = _command_qp([[1.0, 0.0], [0.0, 1.0]], [-1.0, 0.0], [[1.0, 0.0]], [1.0 - 5e-7], [], [])
    assert solve(qp, 1e-6)[1].status == "optimal"
    with pytest.raises(SolverError) as ej:
        solve(qp, 4e-7)
    assert ej.value.problem is qp


def _singular() -> tuple[Arr, Arr, Arr, Arr, Arr, np.ndarray[Any, np.dtype[np.intc]], int]:
    """The QP min 1/2 x0^2 - 0.3 x0 + x1 s.t. x0 + x1 = 1 (P singular: daqp's proximal iterations): by hand
    x = (1.3, -0.3), lam = -1."""
    C, bu, bl, sense, mi = _stacked([], [], [[1.0, 1.0]], [1.0], 2)
    return np.diag([1.0, 0.0]), np.array([-0.3, 1.0]), C, bu, bl, sense, mi


def test_the_dual_residual_is_the_stationarity_of_daqps_multipliers_and_is_judged_by_the_tolerance() -> None:
    """On a singular-Hessian QP daqp stops its proximal iterations near x = (1.3, -0.3), lam = -1 with a small
    stationarity error |Px + q + C'lam|_inf of its own (x, lam): that is the reported dual residual, accepted
    when tol * 10 * scale exceeds it and refused when it does not."""
    P, q, C, bu, bl, sense, mi = _singular()
    xd, _, flag, out = daqp.solve(P, q, C, bu, bl, sense)
    assert flag == 1 and np.allclose(xd, [1.3, -0.3], atol=1e-6) and np.allclose(out["lam"], [-1.0], atol=1e-6)
    dr = float(np.abs(P @ xd + q + C.T @ out["lam"]).max())
    assert dr > 1e-14  # daqp's proximal stop leaves a residual well above round-off (the premise of this test)
    sc = max(1.0, float(np.abs(xd).max()))
    x, _, info = solve_stacked(P, q, C, bu, bl, sense, mi, 1.0, 1e-6, Tag())
    assert x is not None and np.array_equal(x, xd)
    assert info.dual_residual == pytest.approx(dr, rel=1e-6, abs=0)
    assert solve_stacked(P, q, C, bu, bl, sense, mi, 1.0, 1.5 * dr / (10 * sc), Tag())[2].status == "optimal"
    tag = Tag()
    with pytest.raises(SolverError) as ei:
        solve_stacked(P, q, C, bu, bl, sense, mi, 1.0, 0.5 * dr / (10 * sc), tag)
    assert ei.value.solver == "daqp" and ei.value.problem is tag and "dual residual" in ei.value.status
