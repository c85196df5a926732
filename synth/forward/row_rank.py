"""The rank of the mode assignments of separating and sticking contacts, judged on their constraint rows.

For such an assignment the reference's system matrix is ``M = R_u Wh R_u^T`` (a sticking contact's force columns
are its rows), which squares the rows' singular values; :func:`rank_from_rows` judges its rank on the rows and builds
its maps from their factors (:class:`synth.forward.reference.ForwardModel` calls it during its preparation).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from synth._types import Array
from synth.forward.results import GROUP_FACTOR

__all__ = ["rank_from_rows"]


def rank_from_rows(tol: float, todo: NDArray[np.intp], used: NDArray[np.bool_], Rall: Array, Wh: Array, VEL: Array,
                   singular: Array, vunique: Array, null: dict[int, Array]) -> dict[int, tuple[Array, Array]]:
    """The assignments ``todo`` (of separating and sticking contacts only, not taken by the batched inverse), judged
    on their rows: their maps ``(Q, V)`` (``z = Q vh``, ``v_o = V vh``) by assignment; for the rank-deficient ones
    their null spaces (``null``) and flags (``singular``, ``vunique``) are set here, in place. ``Rall`` (2K, 3): the
    unit constraint rows, ``Wh`` the scaled ``B^-1``, ``VEL`` each assignment's velocity columns.

    For them the used block of ``M`` is ``R_u Wh R_u^T`` (a sticking contact's force columns are its constraint
    rows), whose singular values are those of ``Wh^(1/2) R_u^T`` squared: rows ``e`` from dependent (two contact
    points ``e`` apart) give ``e^2`` in ``M``, below ``tol w`` already for ``e < sqrt(tol)``, and the wedged
    solution (both contacts sticking, forces ``~ |B v_c| / e``) was lost. Here the rank is that of the unit rows
    ``R_u = U S V^T`` (singular values above ``tol S_1``), and the map is built from the factors,
    ``Q_u = -M^+ R_u = -U_r S_r^-1 (V_r^T Wh V_r)^-1 V_r^T``: one division by ``S_r``, not the two of an explicit
    ``M^+``; and the velocity ``v_o = vh + Wh R_u^T Q_u vh`` from the rows' space alone,
    ``V = I - Wh V_r (V_r^T Wh V_r)^-1 V_r^T`` (the ``Wh``-orthogonal projection onto ``R_u``'s null space, zero
    for rank 3), where the product would cancel terms of size ``1 / S_r``. The null space is ``U``'s remaining
    columns.
    """
    D = used.shape[1]
    out: dict[int, tuple[Array, Array]] = {}
    rows_used = used[todo].sum(axis=1)
    for p in sorted(set(rows_used.tolist())):  # one batched SVD per number of used rows
        g = todo[rows_used == p]
        u = np.nonzero(used[g])[1].reshape(g.size, p)  # the used variables of each, in order
        U, S, Vt = np.linalg.svd(Rall[u])  # (n, p, p), (n, min(p, 3)), (n, 3, 3); unit rows: S_1 >= 1
        rank_rows = (S > tol * S[:, :1]).sum(axis=1)
        for rr in sorted(set(rank_rows.tolist())):
            h = np.flatnonzero(rank_rows == rr)
            Vrt = Vt[h, :rr, :]  # (m, rr, 3)
            Vr = Vrt.transpose(0, 2, 1)
            CV = np.linalg.solve(Vrt @ Wh @ Vr, Vrt)  # (V_r^T Wh V_r)^-1 V_r^T
            Qu = -(U[h, :, :rr] / S[h, None, :rr]) @ CV  # (m, p, 3)
            Vmap = np.eye(3) - Wh @ Vr @ CV  # (m, 3, 3)
            r = rr + D - p  # the unused variables are regular (w on the diagonal)
            for a, i in enumerate(g[h].tolist()):
                ui = u[h[a]]
                Qi = np.zeros((D, 3))
                Qi[ui] = Qu[a]
                out[i] = (Qi, Vmap[a])
                if r == D:  # regular
                    continue
                nul = np.zeros((D, D - r))
                nul[ui] = U[h[a], :, rr:]
                null[i] = nul
                singular[i] = True
                vnull = float(np.abs(VEL[i] @ nul).max())
                vunique[i] = vnull <= GROUP_FACTOR * tol * max(1.0, float(np.abs(VEL[i]).max()))
    return out
