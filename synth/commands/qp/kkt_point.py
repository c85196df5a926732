r"""The nominal command QP solved on plain floats at its KKT point, certified by the KKT check (the default solve of
the control-rate nominal QP; ``SolverInfo.name`` is :data:`NAME`).

The nominal QP of :mod:`synth.commands.qp.nominal`, in ``y = (v_o, lam)`` (normalized units), is

.. math::

    \min_y \; |v_o - v_t|^2 + \sum_j c_j (\lambda_j - \lambda^*_j)^2

subject to ``E v_o = 0`` (the rows ``E``: ``n'_k`` of every contact, and ``v_f_k`` of a sticking one),
``sigma_k v_f_k . v_o >= 0`` (sliding contacts), ``lam_n >= 0`` and ``|lam_t| <= mu lam_n`` (sticking), with
``c_j > 0``. It separates into ``v_o`` and ``lam``. The targets ``lam*`` meet their constraints (``lam*_n > 0``,
``lam*_t = 0``), so ``lam = lam*``; with every inequality inactive, ``v_o`` is the projection of ``v_t`` onto the
null space of ``E``:

.. math::

    v_o = v_t - E^T z, \quad (E E^T) z = E v_t, \quad \nu = 2 z

(``nu``: the multipliers of ``E v_o = 0``; every inequality's multiplier is zero). That is the active set of a
well-posed nominal command: the desired motion ``v_t`` slides each sliding contact faster than the stick tolerance
and lies in the contacts' tangent planes up to rounding. The candidate is accepted only when it is exactly
primal feasible (every ``sigma_k v_f_k . v_o >= 0`` and ``lam*_n > 0`` as computed) and its KKT residuals, computed
from the QP's rows and multipliers as :func:`synth.commands.qp.kkt.kkt_arrays` defines them (primal residual, dual
residual ``|P y + q + C^T mult|_inf``, duality gap), pass :func:`synth.commands.qp.kkt.checked`. A point that
passes is *the* solution of the strictly convex QP. Otherwise (another active set, ``E E^T`` ill-conditioned,
more than three equality rows) :func:`kkt_point` returns None and the caller solves the QP with daqp.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple

from synth._types import Vec3, WRows
from synth.commands.qp.build import PRESS_TOL, check_pair_presses, check_presses, target_split
from synth.commands.qp.kkt import checked
from synth.commands.result import SolverInfo
from synth.errors import SolverError
from synth.geometry.contact import ContactScalars
from synth.geometry.desired import SLIDING_SENSE

#: ``SolverInfo.name`` of a nominal QP solved by :func:`kkt_point`.
NAME = "kkt-point"

#: A squared pivot of the Cholesky factor of ``E E^T`` at or below this times its largest diagonal entry makes
#: :func:`kkt_point` refuse (the caller's solver decides); only a larger one is accepted.
PIVOT_REL = 1e-10

_Holder = namedtuple("_Holder", "scalars")


def kkt_point(gs: tuple[ContactScalars, ...], modes: tuple[str, ...], vt: Vec3, *, push: float,
              force_weight: float, beta: tuple[float, ...], W_rows: WRows,
              tol: float = 1e-6) -> tuple[list[float], list[Vec3], list[float], SolverInfo] | None:
    """The nominal QP's solution ``y = (v_o, lam)`` at the KKT point of the module docstring, or None.

    Parameters
    ----------
    gs : tuple of ContactScalars
        The contacts (one or two).
    modes : tuple of str
        Desired mode per contact.
    vt : (float, float, float)
        Desired motion in normalized units.
    push, force_weight, beta
        As for :func:`synth.commands.qp.nominal.nominal_parts` (``push`` normalized).
    W_rows : three 3-tuples
        ``B^-1`` in normalized units.
    tol : float
        The KKT check's tolerance (:func:`synth.commands.qp.kkt.checked`).

    Returns
    -------
    (y, WG, targets, info) or None
        ``y`` as a list (``3 + m``), ``WG`` the columns ``B^-1 d_j`` of the force variables (``v_c = v_o - sum_j WG_j
        lam_j``), the targets ``lam*`` and the :class:`SolverInfo` (name :data:`NAME`, ``iterations`` 1); None when
        the candidate is not certified.

    Raises
    ------
    IllPosedError
        As :func:`synth.commands.qp.nominal.nominal_parts`: a sliding contact not pressed by its reaction, or two
        that can never be pressed.
    """
    t_start = time.perf_counter()
    K = len(modes)
    if "stick" not in modes:
        return _sliding(gs, modes, vt, push, force_weight, beta, W_rows, tol, t_start)
    (W00, W01, W02), (W10, W11, W12), (W20, W21, W22) = W_rows
    WG: list[Vec3] = []
    ds: list[Vec3] = []
    dn: list[float] = []
    meta: list[tuple[int, str]] = []
    E: list[Vec3] = []  # the equality rows on v_o
    slides: list[tuple[int, float, float, float]] = []  # (sigma, v_f) of the sliding contacts
    sticks_mu: dict[int, float] = {}  # index of lam_t in lam -> mu, of the sticking contacts
    for k in range(K):
        g = gs[k]
        mo = modes[k]
        sig = SLIDING_SENSE[mo]
        n0, n1, n2 = g.nx, g.ny, g.nq / g.rho
        f0, f1, f2 = g.ny, -g.nx, g.vq / g.rho
        s = -sig * g.mu
        d0, d1, d2 = n0 + s * f0, n1 + s * f1, n2 + s * f2
        Wd = (W00 * d0 + W01 * d1 + W02 * d2, W10 * d0 + W11 * d1 + W12 * d2, W20 * d0 + W21 * d1 + W22 * d2)
        WG.append(Wd)
        ds.append((d0, d1, d2))
        dn.append(math.sqrt(d0 * d0 + d1 * d1 + d2 * d2))
        E.append((n0, n1, n2))
        if sig != 0:
            meta.append((k, "n"))
            slides.append((sig, f0, f1, f2))
            if K == 1:
                nWd = n0 * Wd[0] + n1 * Wd[1] + n2 * Wd[2]
                sc = math.sqrt((n0 * n0 + n1 * n1 + n2 * n2) * (Wd[0] * Wd[0] + Wd[1] * Wd[1] + Wd[2] * Wd[2]))
                if nWd <= PRESS_TOL * sc:
                    check_presses(k, mo, nWd, sc)
        else:
            WG.append((W00 * f0 + W01 * f1 + W02 * f2, W10 * f0 + W11 * f1 + W12 * f2,
                       W20 * f0 + W21 * f1 + W22 * f2))
            sticks_mu[len(meta) + 1] = g.mu
            meta += [(k, "n"), (k, "t")]
            E.append((f0, f1, f2))
    if len(E) > 3:  # two sticking contacts: v_o = 0 with more rows than unknowns (the solver decides)
        return None
    if K == 2 and len(slides) == 2 and _never_pressed(E[0], E[1], WG[0], WG[1]):
        check_pair_presses([_Holder(g) for g in gs], ds, WG)
    tg = target_split(ds, dn, W_rows, push, beta if K == 2 else (1.0,) * K, meta)
    # the lam part: lam = lam*, with P's diagonal entries c_j and q's entries -c_j lam*_j
    tmax = max(max(tg), -min(tg))
    ws = 2.0 * push * push * force_weight
    pr = 0.0  # primal residual
    dr = 0.0  # dual residual: the lam entries of P y + q (every inequality's multiplier is zero)
    gap = 0.0
    qmax = 0.0
    for j, t in enumerate(tg):
        c = ws / (t * t) if t != 0 else ws / (tmax * tmax)
        gj = c * t + -c * t
        if abs(gj) > dr:
            dr = abs(gj)
        gap += t * gj
        if abs(c * t) > qmax:
            qmax = abs(c * t)
        if meta[j][1] == "n":
            if not t > 0.0:
                return None
        elif abs(t) - sticks_mu[j] * tg[j - 1] > pr:  # |lam_t| - mu lam_n
            pr = abs(t) - sticks_mu[j] * tg[j - 1]
    # the v_o part: v_o = v_t - E^T z with (E E^T) z = E v_t
    z = _gram_solve(E, vt)
    if z is None:
        return None
    vt0, vt1, vt2 = vt
    o0, o1, o2 = vt0, vt1, vt2
    for zi, e in zip(z, E, strict=True):
        o0 -= zi * e[0]
        o1 -= zi * e[1]
        o2 -= zi * e[2]
    # primal feasibility, exactly: every sliding contact in its sense (else another active set: the solver decides)
    for sig, f0, f1, f2 in slides:
        if -sig * (f0 * o0 + f1 * o1 + f2 * o2) > 0.0:
            return None
    # the equality rows' residuals, the v_o entries of P y + q + E^T nu (nu = 2 z) and the duality gap
    # y . g - (E v_o) . nu
    g0, g1, g2 = 2.0 * o0 - 2.0 * vt0, 2.0 * o1 - 2.0 * vt1, 2.0 * o2 - 2.0 * vt2
    for zi, e in zip(z, E, strict=True):
        r = e[0] * o0 + e[1] * o1 + e[2] * o2
        if abs(r) > pr:
            pr = abs(r)
        ni = 2.0 * zi
        gap -= r * ni
        g0 += ni * e[0]
        g1 += ni * e[1]
        g2 += ni * e[2]
    gap += o0 * g0 + o1 * g1 + o2 * g2
    dr = max(dr, abs(g0), abs(g1), abs(g2))
    scale = max(qmax, 2.0 * abs(vt0), 2.0 * abs(vt1), 2.0 * abs(vt2))  # |q|_inf
    y = [o0, o1, o2, *tg]
    # the rows' largest coefficient (E's entries; 1 and mu in a friction row) times |y|_inf
    cmax = max([abs(c) for e in E for c in e] + ([1.0, *sticks_mu.values()] if sticks_mu else []))
    pscale = cmax * max(max(y), -min(y))
    try:
        info = checked(NAME, (pr, dr, gap), scale, y, time.perf_counter() - t_start, 1, tol, None, pscale=pscale)
    except SolverError:
        return None
    return y, WG, tg, info


def _sliding(gs: tuple[ContactScalars, ...], modes: tuple[str, ...], vt: Vec3, push: float, force_weight: float,
             beta: tuple[float, ...], W_rows: WRows, tol: float,
             t_start: float) -> tuple[list[float], list[Vec3], list[float], SolverInfo] | None:
    """:func:`kkt_point` when every contact slides (one or two): the same point and check, without the lists of the
    general case. ``E`` is the contacts' normals, ``lam`` one normal force per contact along ``d_k = n'_k - sigma_k
    mu_k v_f_k``."""
    (W00, W01, W02), (W10, W11, W12), (W20, W21, W22) = W_rows
    K = len(modes)
    g = gs[0]
    sig0 = SLIDING_SENSE[modes[0]]
    a0, a1, a2 = g.nx, g.ny, g.nq / g.rho  # n'_0
    f0, f1, f2 = g.ny, -g.nx, g.vq / g.rho  # v_f_0
    s = -sig0 * g.mu
    d0, d1, d2 = a0 + s * f0, a1 + s * f1, a2 + s * f2
    Wd0 = (W00 * d0 + W01 * d1 + W02 * d2, W10 * d0 + W11 * d1 + W12 * d2, W20 * d0 + W21 * d1 + W22 * d2)
    dn0 = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    vt0, vt1, vt2 = vt
    if K == 1:
        nWd = a0 * Wd0[0] + a1 * Wd0[1] + a2 * Wd0[2]
        sc = math.sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (Wd0[0] * Wd0[0] + Wd0[1] * Wd0[1] + Wd0[2] * Wd0[2]))
        if nWd <= PRESS_TOL * sc:
            check_presses(0, modes[0], nWd, sc)
        WG = [Wd0]
        tg = target_split([(d0, d1, d2)], [dn0], W_rows, push, (1.0,), [(0, "n")])
        # v_o = v_t - z n'_0, z = n'_0 . v_t / |n'_0|^2
        aa = a0 * a0 + a1 * a1 + a2 * a2
        z0 = (a0 * vt0 + a1 * vt1 + a2 * vt2) / aa
        o0, o1, o2 = vt0 - z0 * a0, vt1 - z0 * a1, vt2 - z0 * a2
        if -sig0 * (f0 * o0 + f1 * o1 + f2 * o2) > 0.0:
            return None
        r0 = a0 * o0 + a1 * o1 + a2 * o2
        pr = abs(r0)
        nu0 = 2.0 * z0
        g0, g1, g2 = 2.0 * o0 - 2.0 * vt0 + nu0 * a0, 2.0 * o1 - 2.0 * vt1 + nu0 * a1, 2.0 * o2 - 2.0 * vt2 + nu0 * a2
        gap = -r0 * nu0
    else:
        h = gs[1]
        sig1 = SLIDING_SENSE[modes[1]]
        b0, b1, b2 = h.nx, h.ny, h.nq / h.rho  # n'_1
        e0, e1, e2 = h.ny, -h.nx, h.vq / h.rho  # v_f_1
        s = -sig1 * h.mu
        c0, c1, c2 = b0 + s * e0, b1 + s * e1, b2 + s * e2
        Wd1 = (W00 * c0 + W01 * c1 + W02 * c2, W10 * c0 + W11 * c1 + W12 * c2, W20 * c0 + W21 * c1 + W22 * c2)
        dn1 = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        WG = [Wd0, Wd1]
        ds = [(d0, d1, d2), (c0, c1, c2)]
        if _never_pressed((a0, a1, a2), (b0, b1, b2), Wd0, Wd1):
            check_pair_presses([_Holder(g), _Holder(h)], ds, WG)
        tg = target_split(ds, [dn0, dn1], W_rows, push, beta, [(0, "n"), (1, "n")])
        z = _gram_solve([(a0, a1, a2), (b0, b1, b2)], vt)
        if z is None:
            return None
        z0, z1 = z
        o0, o1, o2 = vt0 - z0 * a0 - z1 * b0, vt1 - z0 * a1 - z1 * b1, vt2 - z0 * a2 - z1 * b2
        if -sig0 * (f0 * o0 + f1 * o1 + f2 * o2) > 0.0 or -sig1 * (e0 * o0 + e1 * o1 + e2 * o2) > 0.0:
            return None
        r0 = a0 * o0 + a1 * o1 + a2 * o2
        r1 = b0 * o0 + b1 * o1 + b2 * o2
        pr = max(abs(r0), abs(r1))
        nu0, nu1 = 2.0 * z0, 2.0 * z1
        g0 = 2.0 * o0 - 2.0 * vt0 + nu0 * a0 + nu1 * b0
        g1 = 2.0 * o1 - 2.0 * vt1 + nu0 * a1 + nu1 * b1
        g2 = 2.0 * o2 - 2.0 * vt2 + nu0 * a2 + nu1 * b2
        gap = -r0 * nu0 - r1 * nu1
    ws = 2.0 * push * push * force_weight
    dr = max(abs(g0), abs(g1), abs(g2))
    qmax = max(2.0 * abs(vt0), 2.0 * abs(vt1), 2.0 * abs(vt2))  # |q|_inf
    for t in tg:  # the lam entries: c t - c t with c = ws / t^2 (P's entry), -c t (q's)
        if not t > 0.0:
            return None
        c = ws / (t * t)
        gj = c * t + -c * t
        if abs(gj) > dr:
            dr = abs(gj)
        gap += t * gj
        if c * t > qmax:
            qmax = c * t
    gap += o0 * g0 + o1 * g1 + o2 * g2
    y = [o0, o1, o2, *tg]
    cmax = max(abs(a0), abs(a1), abs(a2)) if K == 1 else max(abs(a0), abs(a1), abs(a2), abs(b0), abs(b1), abs(b2))
    pscale = cmax * max(max(y), -min(y))  # the rows n'_k . v_o = 0: their largest coefficient times |y|_inf
    try:
        info = checked(NAME, (pr, dr, gap), qmax, y, time.perf_counter() - t_start, 1, tol, None, pscale=pscale)
    except SolverError:
        return None
    return y, WG, tg, info


def _never_pressed(n0: Vec3, n1: Vec3, w0: Vec3, w1: Vec3) -> bool:
    """The condition of :func:`synth.commands.qp.build.check_pair_presses`: every ``M_ij = n'_i^T B^-1 d_j`` (``w_j
    = B^-1 d_j``) is ``<= PRESS_TOL max_ij |n'_i| |B^-1 d_j|``."""
    m = max(n0[0] * w0[0] + n0[1] * w0[1] + n0[2] * w0[2], n0[0] * w1[0] + n0[1] * w1[1] + n0[2] * w1[2],
            n1[0] * w0[0] + n1[1] * w0[1] + n1[2] * w0[2], n1[0] * w1[0] + n1[1] * w1[1] + n1[2] * w1[2])
    if m <= 0.0:
        return True
    Ln = max(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2], n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2])
    Lw = max(w0[0] * w0[0] + w0[1] * w0[1] + w0[2] * w0[2], w1[0] * w1[0] + w1[1] * w1[1] + w1[2] * w1[2])
    return m <= PRESS_TOL * math.sqrt(Ln) * math.sqrt(Lw)


def _gram_solve(E: list[Vec3], b: Vec3) -> list[float] | None:
    """``z`` with ``(E E^T) z = E b`` by Cholesky on plain floats (``E``: one to three rows), or None when ``E E^T`` is
    ill-conditioned (a squared pivot at or below :data:`PIVOT_REL` times its largest diagonal entry; for one row, a
    zero row) or ``E`` has more than three rows."""
    r = len(E)
    if r == 1:
        e = E[0]
        a = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
        if not a > 0.0:
            return None
        return [(e[0] * b[0] + e[1] * b[1] + e[2] * b[2]) / a]
    if r == 2:
        e, f = E
        a = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
        c = f[0] * f[0] + f[1] * f[1] + f[2] * f[2]
        m = e[0] * f[0] + e[1] * f[1] + e[2] * f[2]
        dmax = a if a > c else c
        if not a > PIVOT_REL * dmax:  # the first squared pivot (also refuses a = 0)
            return None
        p2 = c - m * m / a  # the second squared pivot
        if not p2 > PIVOT_REL * dmax:
            return None
        u = e[0] * b[0] + e[1] * b[1] + e[2] * b[2]
        w = f[0] * b[0] + f[1] * b[1] + f[2] * b[2]
        z1 = (w - m * u / a) / p2
        return [(u - m * z1) / a, z1]
    if r > 3:
        return None
    G = [[a[0] * c[0] + a[1] * c[1] + a[2] * c[2] for c in E] for a in E]
    rhs = [a[0] * b[0] + a[1] * b[1] + a[2] * b[2] for a in E]
    dmax = max(G[0][0], G[1][1], G[2][2])
    L: list[list[float]] = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i + 1):
            s = G[i][j] - sum(L[i][k] * L[j][k] for k in range(j))
            if i == j:
                if not s > PIVOT_REL * dmax:
                    return None
                L[i][i] = math.sqrt(s)
            else:
                L[i][j] = s / L[j][j]
    w3: list[float] = []
    for i in range(3):
        w3.append((rhs[i] - sum(L[i][k] * w3[k] for k in range(i))) / L[i][i])
    z = [0.0] * 3
    for i in (2, 1, 0):
        z[i] = (w3[i] - sum(L[k][i] * z[k] for k in range(i + 1, 3))) / L[i][i]
    return z
