"""The daqp backend (the default): a dense, exact active-set solver, called directly on the stacked form.

daqp takes ``bl <= C x <= bu`` with row types (``sense``: 0 inequality, 5 equality); :attr:`CommandQP.stacked`
is that form. The direct call saves qpsolvers' per-call checks (about 10 us, a third of a nominal command's
budget) and keeps daqp's exit flag, so that a cycling or iteration-limited solve is reported as such instead of
as an infeasible QP.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from synth._types import Array
from synth.commands.qp.build import CommandQP
from synth.commands.qp.kkt import checked, kkt_arrays, primal_scale
from synth.commands.result import SolverInfo
from synth.errors import SolverError

NAME = "daqp"


def solve(qp: CommandQP, tol: float) -> tuple[Array | None, SolverInfo]:
    """Solve ``qp`` with daqp and check the answer (:func:`synth.commands.qp.kkt.checked`)."""
    C, bu, bl, sense = qp.stacked
    asc = np.ascontiguousarray  # daqp reads the buffers as C-ordered (a strided view would be misread)
    x, _, info = solve_stacked(asc(qp.P), asc(qp.q), C, bu, bl, sense, qp.G.shape[0], qp.scale, tol, qp)
    return x, info


def solve_stacked(P: Array, q: Array, C: Array, bu: Array, bl: Array, sense: NDArray[np.intc], mi: int,
               scale: float, tol: float, problem: Any, PCq: Array | None = None,
               zero_rhs: bool = False) -> tuple[Array | None, list[float] | None, SolverInfo]:
    """``min 1/2 x'Px + q'x`` s.t. ``bl <= C x <= bu`` (rows typed by ``sense``, the ``mi`` inequality rows
    first) with daqp on C-ordered arrays, then the KKT check (:func:`kkt_arrays`, :func:`checked`).

    Returns ``(x, x as a list, info)``, or ``(None, None, info)`` when daqp reports the QP infeasible.
    ``PCq`` and ``zero_rhs`` (``bu`` is all zeros) let the check skip work. Raises SolverError for any
    other daqp failure (exit flags in ``_DAQP_FAILURES``), an exception, or a failed check.
    """
    import daqp

    t0 = time.perf_counter()
    try:
        x, _, flag, out = daqp.solve(P, q, C, bu, bl, sense)
    except Exception as exc:  # backend errors become synth's own
        raise SolverError("daqp", f"raised {type(exc).__name__}: {exc}", problem) from exc
    dt = time.perf_counter() - t0
    if flag == -1:
        return None, None, SolverInfo("daqp", "infeasible", float("nan"), float("nan"), float("nan"), dt,
                                      out["iterations"])
    if flag <= 0:
        raise SolverError("daqp", f"exit flag {flag}: {_DAQP_FAILURES.get(flag, 'unknown failure')}", problem)
    xl = x.tolist()
    res = kkt_arrays(P, q, C, None if zero_rhs else bu, mi, x, out["lam"], PCq)
    return x, xl, checked("daqp", res, scale, xl, dt, out["iterations"], tol, problem,
                          pscale=primal_scale(C, bu, xl))


#: daqp's exit flags below zero (daqp's ``api.h``); -1 (infeasible) is an answer, the others are failures.
_DAQP_FAILURES = {-2: "the active-set method cycled", -3: "the QP is unbounded below",
                  -4: "the iteration limit was reached", -5: "the Hessian is not positive definite",
                  -6: "the equality constraints over-determine the problem", -7: "the time limit was reached",
                  -8: "the problem type is not supported"}


