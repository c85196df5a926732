"""Every other backend, through qpsolvers' unified interface (``qpsolvers.solve_problem``).

Sparse-only solvers get CSC matrices; OSQP gets tight tolerances and polishing (:func:`solver_options`), so
that its answer passes the same KKT check as daqp's.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from synth._types import Array
from synth.commands.qp.build import CommandQP
from synth.commands.qp.kkt import checked, kkt_residuals, primal_scale
from synth.commands.result import SolverInfo
from synth.errors import SolverError


def available() -> list[str]:
    """The backends qpsolvers finds installed."""
    import qpsolvers

    return list(qpsolvers.available_solvers)


def solver_options(name: str) -> dict[str, Any]:
    """Backend options for an exact answer: OSQP gets tight tolerances and polishing."""
    if name == "osqp":
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 200000, "verbose": False}
    return {}


def solve(qp: CommandQP, tol: float, name: str) -> tuple[Array | None, SolverInfo]:
    """Solve ``qp`` with qpsolvers' backend ``name`` and check the answer; ``x`` is None when it is infeasible."""
    t0 = time.perf_counter()
    x, lam, iters = _solve_qpsolvers(qp, name)
    dt = time.perf_counter() - t0
    if x is None:
        return None, SolverInfo(name, "infeasible", float("nan"), float("nan"), float("nan"), dt, iters)
    xl = x.tolist()
    C, bu, _, _ = qp.stacked
    return x, checked(name, kkt_residuals(qp, x, lam), qp.scale, xl, dt, iters, tol, qp,
                      pscale=primal_scale(C, bu, xl))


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


