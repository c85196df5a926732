"""The KKT check judges a violated constraint by the constraints' own size, never by the cost's.

A box QP ``min 1/2 p |x - x*|^2`` s.t. ``x <= 1`` with ``x* = (3.9, 0)``: its exact optimum is ``(1, 0)``. The
point ``x* `` itself violates the box by 2.9; its dual residual (``p (x - x*) = 0``) vanishes, so only the primal
test can refuse it, and with ``p = 3e12`` the cost scale ``|q|`` is 1.2e13.
"""

from __future__ import annotations

import numpy as np
import pytest

from synth.commands.qp.backends.daqp_ import solve_stacked
from synth.commands.qp.kkt import checked, kkt_arrays, primal_scale
from synth.errors import SolverError

TOL = 1e-6


def box_qp(p: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(P, q, C, bu)`` of the box QP with cost weight ``p``."""
    xs = np.array([3.9, 0.0])
    return p * np.eye(2), -p * xs, np.eye(2), np.ones(2)


@pytest.mark.parametrize("p", [1.0, 1e3, 3e12])
def test_a_point_outside_the_box_is_refused_whatever_the_cost_weight(p: float) -> None:
    """``x*`` (outside the box by 2.9, dual residual 0) is a SolverError for every weight; the exact optimum
    ``(1, 0)`` with its multiplier ``p 2.9`` on the first row is accepted."""
    P, q, C, bu = box_qp(p)
    xs = [3.9, 0.0]
    res = kkt_arrays(P, q, C, bu, 2, np.array(xs), np.zeros(2))
    assert res[0] == pytest.approx(2.9) and res[1] == 0.0
    scale = float(np.max(np.abs(q)))
    with pytest.raises(SolverError, match="primal residual 2.9"):
        checked("t", res, scale, xs, 0.0, None, TOL, None, pscale=primal_scale(C, bu, xs))
    xo, lam = np.array([1.0, 0.0]), np.array([2.9 * p, 0.0])
    res_o = kkt_arrays(P, q, C, bu, 2, xo, lam)
    info = checked("t", res_o, scale, xo.tolist(), 0.0, None, TOL, None, pscale=primal_scale(C, bu, xo.tolist()))
    assert info.status == "optimal"


@pytest.mark.parametrize("p", [1.0, 1e3, 3e12])
def test_daqp_answers_the_box_qp_with_its_optimum_or_an_error_never_the_outside_point(p: float) -> None:
    """Through the daqp backend's check: whatever daqp returns is the optimum (1, 0) or a SolverError. (daqp 0.11
    returns x* itself for p = 3e12, its own tolerances being absolute; the check used to accept it, the primal
    residual 2.9 being judged against |q| = 1.2e13.)"""
    P, q, C, bu = box_qp(p)
    try:
        x, _, info = solve_stacked(P, q, C, bu, np.full(2, -1e30), np.zeros(2, dtype=np.intc), 2,
                                   float(np.max(np.abs(q))), TOL, None)
    except SolverError as exc:
        assert p > 1e3 and "primal residual" in str(exc)
        return
    assert x is not None and info.status == "optimal"
    assert np.allclose(x, [1.0, 0.0], atol=1e-9)


def test_the_primal_scale_is_the_largest_term_of_the_residual() -> None:
    """``max(|rhs|_inf, |C|_max |x|_inf)``: each of the two terms can be the larger; an empty row set gives 0."""
    C = np.array([[2.0, -0.5], [0.0, 1.0]])
    assert primal_scale(C, np.array([1.0, -7.0]), [0.5, -1.5]) == 7.0
    assert primal_scale(C, np.array([1.0, -2.0]), [0.5, -1.5]) == 3.0
    assert primal_scale(C, np.array([1.0, -2.0]), [4.0, -1.5]) == 8.0
    assert primal_scale(np.zeros((0, 2)), np.zeros(0), [4.0, -1.5]) == 0.0
