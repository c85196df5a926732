"""Solving a command QP and checking the answer: daqp directly, any other backend through qpsolvers,
and the KKT residuals of every solution."""

from __future__ import annotations

import operator
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from synth._types import Array
from synth.commands.qp.build import CommandQP
from synth.commands.result import SolverInfo
from synth.errors import SolverError

#: Default backend: dense, active-set, exact.
DEFAULT_SOLVER = "daqp"


def solver_options(name: str) -> dict[str, Any]:
    """Backend options for an exact answer: OSQP gets tight tolerances and polishing."""
    if name == "osqp":
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 200000, "verbose": False}
    return {}


def solve_qp(qp: CommandQP, solver: str | None = None, *, tol: float = 1e-6) -> tuple[Array | None, SolverInfo]:
    """Solve ``qp`` and check the answer against its KKT conditions.

    The default backend, daqp, is called directly on the stacked form ``[G; A] x`` (inequalities,
    then equalities, as qpsolvers stacks them); every other backend goes through
    ``qpsolvers.solve_problem``. The direct call saves qpsolvers' per-call checks (about 10 us,
    a third of a nominal command's budget) and keeps daqp's exit flag, so that a cycling or
    iteration-limited solve is reported as such instead of as an infeasible QP.

    Returns ``(x, info)``; ``x`` is ``None`` when the backend reports the QP infeasible.

    Raises
    ------
    SolverError
        Unknown or uninstalled backend, a backend failure other than infeasibility, or a solution
        whose residuals exceed ``tol`` (scaled).
    """
    name = DEFAULT_SOLVER if solver is None else solver
    if name == "daqp":
        C, bu, bl, sense = qp.stacked
        asc = np.ascontiguousarray  # daqp reads the buffers as C-ordered (a strided view would be misread)
        x, _, info = solve_daqp(asc(qp.P), asc(qp.q), C, bu, bl, sense, qp.G.shape[0], qp.scale, tol, qp)
        return x, info
    t0 = time.perf_counter()
    x, lam, iters = _solve_qpsolvers(qp, name)
    dt = time.perf_counter() - t0
    if x is None:
        return None, SolverInfo(name, "infeasible", float("nan"), float("nan"), float("nan"), dt, iters)
    return x, checked(name, kkt_residuals(qp, x, lam), qp.scale, x.tolist(), dt, iters, tol, qp)


def solve_daqp(P: Array, q: Array, C: Array, bu: Array, bl: Array, sense: NDArray[np.intc], mi: int,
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
    return x, xl, checked("daqp", res, scale, xl, dt, out["iterations"], tol, problem)


def checked(name: str, res: tuple[float, float, float], scale: float, xl: list[float], dt: float,
            iters: int | None, tol: float, problem: Any) -> SolverInfo:
    """The SolverInfo of an optimal solve whose KKT residuals ``res = (primal, dual, gap)`` pass ``tol``,
    relative to ``max(1, scale, |x|_inf)`` (``xl``: the solution as a list); a SolverError (with
    ``problem`` attached) if they do not."""
    pr, dr, gap = res
    sc = max(1.0, scale, max(xl), -min(xl))
    if not (pr <= tol * sc and dr <= tol * sc * 10 and abs(gap) <= tol * sc * sc * 10):
        raise SolverError(name, f"inaccurate solution: primal residual {pr:.3g}, dual residual {dr:.3g}, "
                          f"duality gap {gap:.3g} (tolerance {tol:g} x {sc:.3g})", problem)
    return SolverInfo(name, "optimal", pr, dr, gap, dt, iters)


#: daqp's exit flags below zero (daqp's ``api.h``); -1 (infeasible) is an answer, the others are failures.
_DAQP_FAILURES = {-2: "the active-set method cycled", -3: "the QP is unbounded below",
                  -4: "the iteration limit was reached", -5: "the Hessian is not positive definite",
                  -6: "the equality constraints over-determine the problem", -7: "the time limit was reached",
                  -8: "the problem type is not supported"}


def _solve_qpsolvers(qp: CommandQP, name: str) -> tuple[Array | None, Array | None, int | None]:
    import qpsolvers

    if name not in qpsolvers.available_solvers:
        raise SolverError(name, f"not available; installed QP backends: {', '.join(qpsolvers.available_solvers)} "
                          f"(install another with pip, e.g. `pip install qpsolvers[{name}]`)")
    P, G, A = qp.P, qp.G, qp.A
    if name in qpsolvers.sparse_solvers and name not in qpsolvers.dense_solvers:
        from scipy import sparse

        P, G, A = sparse.csc_matrix(P), sparse.csc_matrix(G), sparse.csc_matrix(A)
    prob = qpsolvers.Problem(P, qp.q, G if qp.G.size else None, qp.h if qp.G.size else None,
                             A if qp.A.size else None, qp.b if qp.A.size else None)
    try:
        with warnings.catch_warnings():
            # backends' own deprecation notices are not the user's concern, and their status warnings
            # ("OSQP exited with status 'primal infeasible'") are reported through the returned status
            warnings.simplefilter("ignore", DeprecationWarning)
            warnings.simplefilter("ignore", PendingDeprecationWarning)
            warnings.filterwarnings("ignore", message=".*exited with status", category=UserWarning)
            sol = qpsolvers.solve_problem(prob, solver=name, **solver_options(name))
    except Exception as exc:  # backend errors become synth's own
        raise SolverError(name, f"raised {type(exc).__name__}: {exc}", qp) from exc
    if not sol.found or sol.x is None:
        return None, None, None
    if sol.z is None and sol.y is None:
        return np.asarray(sol.x, dtype=float), None, None
    mi, me = qp.G.shape[0], qp.A.shape[0]
    lam = np.concatenate((np.zeros(mi) if sol.z is None else sol.z, np.zeros(me) if sol.y is None else sol.y))
    return np.asarray(sol.x, dtype=float), lam, None


def kkt_residuals(qp: CommandQP, x: Array, lam: Array | None) -> tuple[float, float, float]:
    """KKT residuals of ``x`` with multipliers ``lam`` (for the rows of ``[G; A]``, see ``CommandQP.stacked``).

    Returns the primal residual ``max(0, Gx - h, |Ax - b|)``, the dual residual
    ``|Px + q + C' lam|_inf`` and the duality gap ``x'Px + q'x + bu' lam``, computed as
    ``x . g - (Cx - bu) . lam`` with ``g = Px + q + C' lam`` (0 for an exact KKT point). Without
    multipliers only the primal residual is computed.
    """
    C, bu, _, _ = qp.stacked
    return kkt_arrays(qp.P, qp.q, C, bu, qp.G.shape[0], x, lam)


def kkt_arrays(P: Array, q: Array, C: Array, bu: Array | None, mi: int, x: Array, lam: Array | None,
               PCq: Array | None = None) -> tuple[float, float, float]:
    """:func:`kkt_residuals` for ``min 1/2 x'Px + q'x`` s.t. the first ``mi`` rows of ``C x <= bu``, the
    others ``C x = bu`` (``bu = None``: zero). ``PCq``, if given, is ``[P; C; q']`` in one array, so that
    the gradient ``Px + q + C' lam = [x; lam; 1] @ PCq`` (``P`` symmetric) is one product."""
    ra = C @ x if bu is None else C @ x - bu
    r = ra.tolist()  # reductions on lists: cheaper than numpy's for the few rows of a command QP
    req = r[mi:]
    pr = max(0.0, max(r[:mi], default=0.0), max(req, default=0.0), -min(req, default=0.0))
    if lam is None:
        return pr, 0.0, 0.0
    g = P @ x + lam @ C + q if PCq is None else np.concatenate((x, lam, _ONE)) @ PCq
    gl = g.tolist()
    return pr, max(max(gl), -min(gl)), sum(map(operator.mul, x.tolist(), gl)) - sum(map(operator.mul, r, lam.tolist()))


_ONE = np.ones(1)
