r"""The two-contact margin QP in reduced variables: the same optimization as the scenario QP, without its forces.

:func:`synth.commands.qp.tracking._solve` poses the margin-maximizing QP over ``S`` scenarios in the variables
``x = (v_c, lam^1, ..., lam^S, tau)`` (``3 + 2 S + 1`` of them for two sliding contacts). Its equality rows
``n'_sk . v_o^s = 0`` (``k = 0, 1``) fix every scenario's forces as a linear function of the command: with the
sliding cone edges ``d_sk = n'_sk - sigma_k mu_s v_f_sk`` (columns of ``D_s``, shape ``(3, 2)``), ``N_s`` the rows
``n'_sk`` (shape ``(2, 3)``) and ``W = B^-1``,

.. math::

    \lambda^s = L_s v_c, \qquad L_s = -(N_s W D_s)^{-1} N_s \ (2 \times 3), \qquad
    v_o^s = \Pi_s v_c, \qquad \Pi_s = I + W D_s L_s \ (3 \times 3).

Substituting ``x = x_0 + T y`` turns both phases of the margin QP into QPs in ``y``, three or four variables, with
the same objective values on the same feasible set, hence the same unique optimum:

* phase 1 (maximize ``tau`` with the nominal motion held at ``v_t``): ``y = (lam^0, tau)``,
  ``v_c = v_t - W D_0 lam^0`` (so ``v_o^0 = v_t`` exactly, as the equality ``V_0 x = v_t`` required);
* phase 2 (the tracking objective, ``tau >= 0.98 tau*``): ``y = (v_c, tau)``.

Every inequality of the full QP (normal forces ``>= f_min``, sliding speeds ``>= s_min``, margin rows
``lam_n >= lam_ref tau``, the 400-row push budget, the jam cuts on ``v_c``) becomes a row in ``y``; the objective
``1/2 x'Px + q'x`` becomes ``1/2 y'(T'PT)y + (T'(P x_0 + q))'y``. The solve is daqp's, KKT-checked on the reduced
QP (:func:`synth.commands.qp.backends.daqp_.solve_stacked`); the result is returned as the full ``x`` so that the
caller reads it as before. Units: the normalized units of :func:`synth.commands.qp.tracking._units` (velocities
[1], forces [1]).

:func:`reduced_margin_qp` returns None when the reduction does not apply: not two contacts, a sticking or
separating desired mode, a backend without the stacked form, or a pair matrix ``N_s W D_s`` too close to singular
for the elimination to be exact to rounding (then the full QP is solved as before).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from synth._types import Array
from synth.commands.qp.backends import stacked
from synth.commands.result import SolverInfo
from synth.geometry.desired import SLIDING_SENSE

#: At or below this ``|det(N_s W D_s)| / |N_s W D_s|_F^2`` the elimination is not trusted (the full QP is solved).
RCOND_MIN = 1e-8


@dataclass
class ReducedMarginQP:
    """The margin QP of two sliding contacts over ``S`` scenarios, reduced to the command (see module docstring).

    Attributes
    ----------
    L : array (S, 2, 3)
        ``lam^s = L_s v_c`` (forces per unit command).
    J : array (3, 2)
        ``-W D_0``: phase 1's ``v_c = v_t + J lam^0``.
    rows_v, h_v : array (4 S, 3), (4 S,)
        The full QP's rows on ``v_c``: ``-lam_sk <= -f_min_k`` and ``-sigma_k v_f_sk . v_o^s <= -s_min_k``.
    margin_v : array (2 S, 3)
        The margin rows' ``v_c`` part, ``-L_sk`` (``-lam_sk + lam_ref tau <= 0``).
    lam_ref : float
        The margin's force unit ``max |lam*|``.
    budget_v : array (M, 3)
        The push budget ``a_i . (W D_0 L_0 v_c) <= push``.
    push : float
        The budget [1].
    v_t : array (3,)
        The desired motion.
    hess_v, grad_v : array (3, 3), (3,)
        The tracking objective ``1/2 v'Hv + g'v`` (plus a constant) of phase 2 at ``x = (v_c, L v_c)``.
    reg_v : array (3, 3)
        ``I + sum_s L_s' L_s``: ``|x|^2 = v_c' reg_v v_c + tau^2`` (the regularization of both phases).
    solve_stacked : callable
        The backend's stacked-form solver (daqp's).
    """

    L: Array
    J: Array
    rows_v: Array
    h_v: Array
    margin_v: Array
    lam_ref: float
    budget_v: Array
    push: float
    v_t: Array
    hess_v: Array
    grad_v: Array
    reg_v: Array
    solve_stacked: Any
    _rows: tuple[Array, Array] | None = None

    def full(self, v_c: Array, tau: float | None = None) -> Array:
        """The full QP's ``x = (v_c, lam^1, ..., lam^S[, tau])`` at command ``v_c``."""
        lam = (self.L @ v_c).ravel()
        parts = [v_c, lam] if tau is None else [v_c, lam, np.array([tau])]
        return np.concatenate(parts)

    def _solve(self, P: Array, q: Array, C: Array, bu: Array) -> tuple[Array | None, SolverInfo]:
        mi = C.shape[0]
        bl = np.full(mi, -1e30)
        sense = np.zeros(mi, dtype=np.intc)
        hl = bu.tolist()
        ql = q.tolist()
        scale = max(max(ql), -min(ql), max(hl), -min(hl))
        y, _, info = self.solve_stacked(np.ascontiguousarray(P), q, np.ascontiguousarray(C), bu, bl, sense, mi,
                                        scale, 1e-6, self)
        return y, info

    def rows(self, cut_rows: Array, cut_h: Array) -> tuple[Array, Array, int, int]:
        """Every inequality on ``v_c`` (``Rv v_c <= h``, the margin rows without their ``tau`` term) and where the
        margin rows are (``nr:nr + nm``)."""
        nr, nm = self.rows_v.shape[0], self.margin_v.shape[0]
        if self._rows is None:
            self._rows = (np.vstack([self.rows_v, self.margin_v, self.budget_v]),
                          np.concatenate([self.h_v, np.zeros(nm), np.full(self.budget_v.shape[0], self.push)]))
        Rv, h = self._rows
        if cut_rows.shape[0]:
            Rv, h = np.vstack([Rv, cut_rows]), np.concatenate([h, cut_h])
        return Rv, h, nr, nm

    def solve(self, cut_rows: Array, cut_h: Array) -> tuple[Array | None, SolverInfo, float | None]:
        """Both phases (:func:`synth.commands.qp.tracking._solve` with ``use_margin``) with the extra rows
        ``cut_rows v_c <= cut_h`` (shape ``(c, 3)``): ``(x without tau, info, margin lam_ref tau*)``."""
        # phase 1: y = (lam^0, tau), v_c = v_t + J lam^0 with J = -W D_0
        J = self.J
        vt = self.v_t
        Rv, h, nr, nm = self.rows(cut_rows, cut_h)
        C1 = np.zeros((Rv.shape[0], 3))
        C1[:, :2] = Rv @ J
        C1[nr:nr + nm, 2] = self.lam_ref
        b1 = h - Rv @ vt
        H = self.reg_v  # I + sum_s L_s' L_s: |x|^2 = v_c' H v_c + tau^2
        P1 = np.zeros((3, 3))
        P1[:2, :2] = 1e-3 * (J.T @ H @ J)
        P1[2, 2] = 1e-3
        q1 = np.zeros(3)
        q1[:2] = 1e-3 * (J.T @ (H @ vt))
        q1[2] = -1.0
        y1, info = self._solve(P1, q1, C1, b1)
        if y1 is None:
            return None, info, None
        tau = float(y1[2])
        if tau > 0.0:
            # phase 2 with tau = 0.98 tau* substituted: at the optimum of 1/2 x'(P + 1e-9 I)x + q'x the variable tau
            # only enters through 1e-9 tau^2 / 2 and the rows lam_ref tau <= lam_n, so it sits at its lower bound
            # 0.98 tau* > 0; the margin rows become lam_n >= 0.98 tau* lam_ref, and y = v_c (three variables)
            h2 = h.copy()
            h2[nr:nr + nm] = -0.98 * tau * self.lam_ref
            y2, info = self._solve(self.hess_v + 1e-9 * H, self.grad_v, Rv, h2)
            if y2 is None:
                return None, info, tau * self.lam_ref
            return self.full(y2), info, tau * self.lam_ref
        y2, info = self._phase2_free_tau(Rv, h, nr, nm, tau)
        if y2 is None:
            return None, info, tau * self.lam_ref
        return self.full(y2[:3]), info, tau * self.lam_ref

    def _phase2_free_tau(self, Rv: Array, h: Array, nr: int, nm: int, tau: float) -> tuple[Array | None, SolverInfo]:
        """Phase 2 in ``y = (v_c, tau)`` with ``tau >= 0.98 tau*`` (rows ``Rv`` on ``v_c``, the margin rows at
        ``nr:nr + nm``): the general form, needed when ``tau* <= 0``."""
        C2 = np.zeros((Rv.shape[0] + 1, 4))
        C2[:-1, :3] = Rv
        C2[nr:nr + nm, 3] = self.lam_ref
        C2[-1, 3] = -1.0
        b2 = np.concatenate([h, [-0.98 * tau]])
        P2 = np.zeros((4, 4))
        P2[:3, :3] = self.hess_v + 1e-9 * self.reg_v
        P2[3, 3] = 1e-9
        q2 = np.zeros(4)
        q2[:3] = self.grad_v
        return self._solve(P2, q2, C2, b2)


def reduced_margin_qp(frames: Array, W: Array, modes: tuple[str, ...], v_t: Array, targets: Array, *, push: float,
                      force_weight: float, f_min: Array, s_min: Array, directions: Array,
                      solver: str | None) -> ReducedMarginQP | None:
    """The reduced margin QP of :func:`synth.commands.qp.tracking._solve`, or None when it does not apply.

    Parameters
    ----------
    frames : array (S, 2, 7)
        Per scenario and contact ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)`` (``ContactState.frame_rows``),
        the nominal scenario first.
    W : array (3, 3)
        ``B^-1`` (normalized units).
    modes : tuple of str
        The desired modes (both must slide).
    v_t : array (3,)
        Desired motion.
    targets : array (2,)
        ``lam*`` per normal force (:func:`synth.commands.qp.build.force_targets`).
    push, force_weight : float
        The QP's push and ``w_f`` (:func:`synth.commands.qp.build.build_command_qp`).
    f_min, s_min : array (2,)
        Minimum normal forces and sliding speeds.
    directions : array (M, 3)
        The push budget's directions ``a_i``: rows ``a_i . (W D_0 lam^0) <= push``.
    solver : str or None
        The QP backend; only one with the stacked form (daqp) is reduced.
    """
    solve_stacked = stacked(solver)
    if solve_stacked is None or len(modes) != 2 or frames.shape[1] != 2:
        return None
    sig = np.array([float(SLIDING_SENSE[m]) for m in modes])
    if not np.all(sig != 0):
        return None
    S = frames.shape[0]
    Np, Vf, mu = frames[:, :, 0:3], frames[:, :, 3:6], frames[:, :, 6]
    D = Np - (sig * mu)[:, :, None] * Vf  # (S, 2, 3): rows d_sk
    WD = D @ W.T  # rows W d_sk (W symmetric)
    M = Np @ WD.transpose(0, 2, 1)  # (S, 2, 2): M[s, i, j] = n'_si . W d_sj
    det = M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]
    fro = (M * M).reshape(S, 4).sum(axis=1)
    if not np.all(np.abs(det) > RCOND_MIN * fro):
        return None
    # L_s = -M_s^-1 N_s by the 2x2 adjugate (M_s is well conditioned here)
    m00, m01, m10, m11 = (M[:, i, j, None] / det[:, None] for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    n0, n1 = Np[:, 0], Np[:, 1]
    L: Array = np.stack((m01 * n1 - m11 * n0, m10 * n0 - m00 * n1), axis=1)  # (S, 2, 3)
    WDc = WD.transpose(0, 2, 1)  # (S, 3, 2): columns W d_sk
    Pi = np.eye(3) + WDc @ L  # (S, 3, 3)
    # rows on v_c: -lam_sk <= -f_min_k, then -sigma_k v_f_sk . v_o^s <= -s_min_k (the full QP's order per scenario)
    slide = -(sig[None, :, None] * Vf) @ Pi  # (S, 2, 3)
    rows_v = np.concatenate([-L, slide], axis=1).reshape(4 * S, 3)
    h_v: Array = np.tile(np.concatenate([-np.asarray(f_min, dtype=float), -np.asarray(s_min, dtype=float)]), S)
    tg = np.asarray(targets, dtype=float)
    tl = tg.tolist()
    tmax = max(max(tl), -min(tl), 1e-300)
    cd = force_weight * push * push / np.where(tg != 0, tg * tg, tmax * tmax)
    # objective sum_s |Pi_s v_c - v_t|^2 + sum_{s,k} cd_k (L_sk v_c - tg_k)^2 as 1/2 v'Hv + g'v (+ const)
    L2: Array = L.reshape(2 * S, 3)
    P3 = Pi.reshape(3 * S, 3)
    hess = 2.0 * (P3.T @ P3 + (L * cd[None, :, None]).reshape(2 * S, 3).T @ L2)
    grad = -2.0 * (np.asarray(v_t, dtype=float) @ Pi.sum(axis=0) + (cd * tg) @ L.sum(axis=0))
    reg = np.eye(3) + L2.T @ L2
    budget = directions @ (WDc[0] @ L[0])
    return ReducedMarginQP(L, -WDc[0], rows_v, h_v, np.negative(L2), float(np.max(np.abs(tg))), budget, push,
                           np.asarray(v_t, dtype=float), hess, grad, reg, solve_stacked)
