"""The KKT check of a command QP's solution: residuals and the acceptance test every backend's answer passes.

For ``min 1/2 x'Px + q'x`` s.t. ``G x <= h``, ``A x = b`` with multipliers ``lam`` of the stacked rows
``C = [G; A]``: the primal residual ``max(0, Gx - h, |Ax - b|)``, the dual residual ``|Px + q + C' lam|_inf``
and the duality gap; :func:`checked` accepts a solution whose primal residual is within ``tol`` of the
constraints' own scale ``max(1, |[h; b]|_inf, |C|_max |x|_inf)`` (:func:`primal_scale`: the size of the terms
of ``Cx - [h; b]``) and whose dual residual and gap are within ``tol`` of ``max(1, |q|_inf, |h|_inf, |x|_inf)``.
Judging the primal residual by ``|q|`` would let a large cost (``P = 3e12 I``) excuse a violated row.
"""

from __future__ import annotations

import math
import operator
from typing import Any

import numpy as np

from synth._types import Array
from synth.commands.qp.build import CommandQP
from synth.commands.result import SolverInfo
from synth.errors import SolverError


def primal_scale(C: Array, rhs: Array, xl: list[float]) -> float:
    """``max(|rhs|_inf, |C|_max |x|_inf)``: the size of the terms of the residual ``C x - rhs`` (``xl``: ``x``
    as a list), the scale :func:`checked` judges the primal residual against."""
    xm = max(max(xl, default=0.0), -min(xl, default=0.0))
    return max(float(np.abs(rhs).max(initial=0.0)), float(np.abs(C).max(initial=0.0)) * xm)


def checked(name: str, res: tuple[float, float, float], scale: float, xl: list[float], dt: float,
            iters: int | None, tol: float, problem: Any, *, pscale: float) -> SolverInfo:
    """The SolverInfo of an optimal solve whose KKT residuals ``res = (primal, dual, gap)`` pass ``tol``: the
    primal one relative to ``max(1, pscale)`` (:func:`primal_scale`), the others relative to
    ``max(1, scale, |x|_inf)`` (``xl``: the solution as a list); a SolverError (with ``problem`` attached) if
    they do not, or if a component of the solution is not finite (``max(0, ...)`` and the scale would let a NaN
    or an infinite ``x`` pass)."""
    pr, dr, gap = res
    if not all(map(math.isfinite, xl)):
        raise SolverError(name, f"non-finite solution x = {xl}", problem)
    sc = max(1.0, scale, max(xl), -min(xl))
    if not (pr <= tol * max(1.0, pscale) and dr <= tol * sc * 10 and abs(gap) <= tol * sc * sc * 10):
        raise SolverError(name, f"inaccurate solution: primal residual {pr:.3g}, dual residual {dr:.3g}, "
                          f"duality gap {gap:.3g} (tolerance {tol:g} x {max(1.0, pscale):.3g} for the primal residual, "
                          f"x {sc:.3g} for the others)", problem)
    return SolverInfo(name, "optimal", pr, dr, gap, dt, iters)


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
    if ra.shape[0] > _MANY_ROWS:  # numpy's reductions (the same maxima; the gap's sums in another order)
        rin, req_a = ra[:mi], ra[mi:]
        pr = max(0.0, float(rin.max()) if mi else 0.0, float(np.abs(req_a).max()) if req_a.size else 0.0)
        if lam is None:
            return pr, 0.0, 0.0
        g = P @ x + lam @ C + q if PCq is None else np.concatenate((x, lam, _ONE)) @ PCq
        return pr, float(np.abs(g).max()), float(x @ g) - float(ra @ lam)
    r = ra.tolist()  # reductions on lists: cheaper than numpy's for the few rows of a command QP
    req = r[mi:]
    pr = max(0.0, max(r[:mi], default=0.0), max(req, default=0.0), -min(req, default=0.0))
    if lam is None:
        return pr, 0.0, 0.0
    g = P @ x + lam @ C + q if PCq is None else np.concatenate((x, lam, _ONE)) @ PCq
    gl = g.tolist()
    return pr, max(max(gl), -min(gl)), sum(map(operator.mul, x.tolist(), gl)) - sum(map(operator.mul, r, lam.tolist()))


_ONE = np.ones(1)

#: Above this many rows the residuals are reduced with numpy (e.g. the robust QP's push budget), below on lists.
_MANY_ROWS = 100
