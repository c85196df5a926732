r"""The fast path's verdict "unique, both contacts sliding as desired" for one command over many two-contact states.

The robust QP checks its command at every scenario of the uncertainty set (33 for two contacts) with
:func:`synth.forward.predict`. :func:`unique_sliding` answers the question that check asks - is the outcome unique,
with both contacts sliding in the desired senses? - for all scenarios at once, with numpy over the scenario axis:
the same arithmetic as :func:`synth.forward.fast_systems._two` (each value computed by the same floating-point
operations in the same order, elementwise), and the same decisions:

* every one of the 15 regular mode assignments other than the desired one is *decisively rejected* by the fast
  path's determinant bound (``q <= 1e-4 / (sqrt 3 tol)`` and a test value below ``-tU q``), and so is
  (separate, separate) (below ``-tU``);
* the desired (slide, slide) assignment is *decisively accepted* (``q`` within the bound and every test value
  ``>= -tol / 2``), its velocity is not near zero (``|V|_inf > 200 tol``: the sticking pair's family then has no
  admissible forces, :func:`synth.forward.fast_results._finish`), both sliding speeds exceed ``2 tv`` (exact), and
  its labels are decisive (``lam_n >= 2 tf``, ``|slip| >= 2 tv``) and those desired.

Then :func:`synth.forward.fast.predict_fast` returns status ``"unique"`` with that one solution, and so does
:func:`synth.forward.predict`. Everything else - a test within its doubt band, an ill-conditioned system, the
sticking pair's rank test in doubt (``m1^2 <= 48e3 tol |Wh|_1``), invalid or non-finite data, a damping matrix that
is not exactly symmetric positive definite - is ``False`` here: "not decided", and the caller runs
:func:`~synth.forward.predict` for that state. Units: as the fast path (``vh = v_c / |v_c|``, ``Bh = B / max diag
B``); the contact data are the fast path's floats ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from synth._types import Array
from synth.forward.fast_results import _SQ3, GROUP_FACTOR
from synth.forward.fast_systems import _UNIT

__all__ = ["contact_floats", "unique_sliding"]

_TINY2 = 2.0**-1000
_SIGNS = np.array([-1.0, 1.0])[:, None, None]


def contact_floats(nx: Array, ny: Array, rx: Array, ry: Array, rho: Array | float, mu: Array) -> Array:
    """The fast path's contact floats ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)``, shape ``(7, ...)``, from the
    normal ``n`` and the lever arm ``r`` [length] as :func:`synth.forward.fast._predict` computes them
    (``n'_q = (n_x r_y - n_y r_x) / rho``, ``v_f = (n_y, -n_x, (n_x r_x + n_y r_y) / rho)``)."""
    return np.stack((nx, ny, (nx * ry - ny * rx) / rho, ny, -nx, (nx * rx + ny * ry) / rho, mu))


def _damping(B: Array) -> tuple[float, tuple[float, ...], float] | None:
    """``(beta, Wh, |Wh|_1)`` as the fast path computes them, or None where it falls back."""
    if type(B) is not np.ndarray or B.shape != (3, 3) or B.dtype != np.float64:
        return None
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = B.tolist()
    if not math.isfinite(b00 + b01 + b02 + b10 + b11 + b12 + b20 + b21 + b22):
        return None
    if b01 != b10 or b02 != b20 or b12 != b21:
        return None
    m2 = b00 * b11 - b01 * b10
    m3 = (b00 * (b11 * b22 - b12 * b21) - b01 * (b10 * b22 - b12 * b20) + b02 * (b10 * b21 - b11 * b20))
    if not (b00 > 0 and m2 > 0 and m3 > 0):
        return None
    beta = max(b00, b11, b22)
    h00, h01, h02, h11, h12, h22 = b00 / beta, b01 / beta, b02 / beta, b11 / beta, b12 / beta, b22 / beta
    c00 = h11 * h22 - h12 * h12
    c01 = h02 * h12 - h01 * h22
    c02 = h01 * h12 - h02 * h11
    det = h00 * c00 + h01 * c01 + h02 * c02
    w00, w01, w02 = c00 / det, c01 / det, c02 / det
    w11 = (h00 * h22 - h02 * h02) / det
    w12 = (h01 * h02 - h00 * h12) / det
    w22 = (h00 * h11 - h01 * h01) / det
    wnorm = max(abs(w00) + abs(w01) + abs(w02), abs(w01) + abs(w11) + abs(w12), abs(w02) + abs(w12) + abs(w22))
    return beta, (w00, w01, w02, w11, w12, w22), wnorm


def unique_sliding(cs: Array, B: Array, v_c: Any, code: tuple[int, int], tol: float = 1e-9) -> Array:
    """Where the fast path's prediction of command ``v_c`` is decisively unique with modes ``code`` (see module).

    Parameters
    ----------
    cs : array (7, 2, S)
        Per field ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)``, contact and state (:func:`contact_floats`).
    B : array (3, 3)
        The damping matrix, common to the states.
    v_c : array_like (3,)
        The command [length/s].
    code : (int, int)
        The desired modes, both sliding: 2 (``slide+``) or 3 (``slide-``) per contact.
    tol : float
        The forward model's tolerance.

    Returns
    -------
    array of bool (S,)
        True where :func:`synth.forward.predict` is certain to return status ``"unique"`` with those modes;
        False where this function does not decide (the caller asks :func:`~synth.forward.predict`).
    """
    S = cs.shape[2]
    no = np.zeros(S, dtype=bool)
    damp = _damping(B)
    vx, vy, vq = (float(x) for x in v_c)
    if (damp is None or code[0] not in (2, 3) or code[1] not in (2, 3) or type(tol) is not float
            or not 0.0 < tol < 1e-4):
        return no
    beta, (w00, w01, w02, w11, w12, w22), wnorm = damp
    s = vx * vx + vy * vy + vq * vq
    if s - s != 0.0 or s < _TINY2 or wnorm > 1e-4 / tol:
        return no
    s = math.sqrt(s)
    vhx, vhy, vhq = vx / s, vy / s, vq / s
    with np.errstate(all="ignore"):
        return _verdict(cs, (w00, w01, w02, w11, w12, w22), wnorm, (vhx, vhy, vhq), s, beta, code, tol)


def _verdict(cs: Array, Wh: tuple[float, ...], wnorm: float, vh: tuple[float, float, float], s: float, beta: float,
             code: tuple[int, int], tol: float) -> Array:
    nx, ny, nq, fx, fy, fq, mu = cs  # each (2, S): contact k = 0, 1
    w00, w01, w02, w11, w12, w22 = Wh
    vhx, vhy, vhq = vh
    u = nx * nx + ny * ny
    Ln = np.sqrt(u + nq * nq)
    Lf = np.sqrt(u + fq * fq)
    t = nx + ny + nq + fq + mu
    good = np.all(np.isfinite(t) & (mu >= 0.0) & (Ln >= _UNIT) & (Lf >= _UNIT), axis=0)
    lmax = np.maximum(np.maximum(Ln[0], Lf[0]), np.maximum(Ln[1], Lf[1]))
    mumax = np.maximum(mu[0], mu[1])
    crej = 3.0 * lmax * (1.0 + mumax)
    # W n', W v_f and the Gram entries, as in _two (k = 0, 1 along the contact axis; [::-1] is the other contact);
    # V[0] = n', V[1] = v_f, so that each line below computes the n' and v_f entries together
    V = cs[:6].reshape(2, 3, 2, cs.shape[2])
    Vx, Vy, Vq = V[:, 0], V[:, 1], V[:, 2]
    WX = w00 * Vx + w01 * Vy + w02 * Vq
    WY = w01 * Vx + w11 * Vy + w12 * Vq
    WQ = w02 * Vx + w12 * Vy + w22 * Vq
    Wnx, Wfx = WX
    Wny, Wfy = WY
    Wnq, Wfq = WQ
    an, af = Vx * vhx + Vy * vhy + Vq * vhq
    gnn, gnf = nx * WX + ny * WY + nq * WQ
    gff = fx * Wfx + fy * Wfy + fq * Wfq
    o = slice(None, None, -1)
    g02, g03 = nx[0] * WX[:, 1] + ny[0] * WY[:, 1] + nq[0] * WQ[:, 1]  # n0 n1, n0 f1
    g12, g13 = fx[0] * WX[:, 1] + fy[0] * WY[:, 1] + fq[0] * WQ[:, 1]  # f0 n1, f0 f1
    # the sticking pair's quick rank test (else _two runs _pair_rank: not decided here)
    px, py, pq = ny[0] * fq[0] - nq[0] * fy[0], nq[0] * fx[0] - nx[0] * fq[0], nx[0] * fy[0] - ny[0] * fx[0]
    m1 = np.abs((nx[1] * px + ny[1] * py + nq[1] * pq) / Ln[1])
    m2 = np.abs((fx[1] * px + fy[1] * py + fq[1] * pq) / Lf[1])
    m1 = np.maximum(m1, m2) / (Ln[0] * Lf[0])
    good &= m1 * m1 > 48e3 * tol * wnorm
    half = -0.5 * tol
    tU = _SQ3 * tol * crej
    qlim = (1e-4 / tol) / _SQ3
    mum = 1.0 + mumax
    A1 = np.maximum(wnorm, mum)
    A2 = 2.0 * wnorm * np.maximum(2.0 * wnorm, mum)
    A3 = 6.0 * wnorm * wnorm * np.maximum(3.0 * wnorm, mum)
    Le = Ln + mu * Lf
    # (separate, separate): rejected below -tU
    t0, t1 = an[0] / Ln[0], an[1] / Ln[1]
    good &= np.minimum(t0, t1) < -tU
    # contact k sticking, l separated (2x2); x_nn = n_l.Wh n_k, x_nf = n_l.Wh f_k, x_fn = f_l.Wh n_k, x_ff = f_l.Wh f_k
    x_nn = g02
    x_nf = np.stack((g12, g03))
    x_fn = x_nf[o]
    x_ff = g13
    anl, afl, Lnl, Lfl, Lel = an[o], af[o], Ln[o], Lf[o], Le[o]
    hnn, hnf, hff = gnn[o], gnf[o], gff[o]
    det = gnn * gff - gnf * gnf
    lnn = (gnf * af - gff * an) / det
    ltt = (gnf * an - gnn * af) / det
    gapl = anl + x_nn * lnn + x_nf * ltt
    tg = gapl / Lnl
    PP = (Ln * Lf) ** 2
    ad = np.abs(det)
    q = 1.0 + A2 * PP / ad
    thr = -tU * q
    tm = mu * lnn
    rej = (lnn < thr) | (tm - ltt < thr) | (tm + ltt < thr) | (tg < thr)
    good &= np.all((q <= qlim) & rej, axis=0)
    # contact k sliding (sense sg = -+ mu_k), l separated (1x1); axis 0: code 2 then 3
    sgk = _SIGNS * mu  # (2 codes, 2 contacts, S): -mu_k, mu_k
    al = gnn + sgk * gnf
    lam = -an / al
    q = 1.0 + (A1 * Ln * Le) / np.abs(al)
    thr = -tU * q
    slip = (af + (gnf + sgk * gff) * lam) / Lf
    slip[1] = -slip[1]
    gl = (anl + (x_nn + sgk * x_nf) * lam) / Lnl
    rej = (lam < thr) | (slip < thr) | (gl < thr)
    good &= np.all((q <= qlim) & rej, axis=(0, 1))
    # contact k sticking, l sliding (sense sg = -+ mu_l), 3x3 by the Schur complement
    wn0 = (gff * x_nn - gnf * x_nf) / det
    wn1 = (gnn * x_nf - gnf * x_nn) / det
    wf0 = (gff * x_fn - gnf * x_ff) / det
    wf1 = (gnn * x_ff - gnf * x_fn) / det
    Sn = hnn - x_nn * wn0 - x_nf * wn1
    Sf = hnf - x_nn * wf0 - x_nf * wf1
    A3k = A3 * PP * Lnl * Lel / ad
    sgl = sgk[:, o]  # -mu_l, mu_l
    Sc = Sn + sgl * Sf
    y = -gapl / Sc
    q = 1.0 + A3k / np.abs(Sc)
    thr = -tU * q
    x0 = lnn - (wn0 + sgl * wf0) * y
    x1 = ltt - (wn1 + sgl * wf1) * y
    tm = mu * x0
    slip = (afl + x_fn * x0 + x_ff * x1 + (hnf + sgl * hff) * y) / Lfl
    slip[1] = -slip[1]
    rej = (y < thr) | (x0 < thr) | (tm - x1 < thr) | (tm + x1 < thr) | (slip < thr)
    good &= np.all((q <= qlim) & rej, axis=(0, 1))
    # both sliding (2x2): axes (code0, code1); the desired one accepted, the three others rejected
    s0 = sgk[:, 0][:, None]  # (2, 1, S): -mu_0, mu_0
    s1 = sgk[:, 1][None, :]  # (1, 2, S): -mu_1, mu_1
    an0, an1, af0, af1 = an[0], an[1], af[0], af[1]
    g00, g01, g11, g22, g23, g33 = gnn[0], gnf[0], gff[0], gnn[1], gnf[1], gff[1]
    a0 = g00 + s0 * g01
    b10 = g02 + s0 * g12
    e0f0 = g01 + s0 * g11
    e0f1 = g03 + s0 * g13
    a1 = g22 + s1 * g23
    b01 = g02 + s1 * g03
    det = a0 * a1 - b01 * b10
    l0 = (b01 * an1 - a1 * an0) / det
    l1 = (b10 * an0 - a0 * an1) / det
    q = 1.0 + (A2 * Ln[0] * Le[0] * Ln[1] * Le[1]) / np.abs(det)
    thr = -tU * q
    sl0 = (af0 + e0f0 * l0 + (g12 + s1 * g13) * l1) / Lf[0]
    sl1 = (af1 + e0f1 * l0 + (g23 + s1 * g33) * l1) / Lf[1]
    sl0[1] = -sl0[1]
    sl1[:, 1] = -sl1[:, 1]
    rejected = (q <= qlim) & ((l0 < thr) | (l1 < thr) | (sl0 < thr) | (sl1 < thr))
    i, j = code[0] - 2, code[1] - 2
    rejected[i, j] = True
    good &= np.all(rejected, axis=(0, 1))
    # the desired one: decisively accepted, exact, its labels decisive and those desired
    L0, L1, S0, S1 = l0[i, j], l1[i, j], sl0[i, j], sl1[i, j]
    good &= (q[i, j] <= qlim) & (L0 >= half) & (L1 >= half) & (S0 >= half) & (S1 >= half)
    e0, e1 = s0[i, 0], s1[0, j]
    Vx = vhx + L0 * (Wnx[0] + e0 * Wfx[0]) + L1 * (Wnx[1] + e1 * Wfx[1])
    Vy = vhy + L0 * (Wny[0] + e0 * Wfy[0]) + L1 * (Wny[1] + e1 * Wfy[1])
    Vq = vhq + L0 * (Wnq[0] + e0 * Wfq[0]) + L1 * (Wnq[1] + e1 * Wfq[1])
    m = np.maximum(np.maximum(np.abs(Vx), np.abs(Vy)), np.abs(Vq))
    good &= m > 2.0 * (GROUP_FACTOR * tol)
    tv = tol * np.maximum(m, 1.0)
    good &= np.minimum(S0, S1) > 2.0 * tv
    lt0, lt1 = e0 * L0, e1 * L1
    fm = np.maximum(np.maximum(np.abs(L0), np.abs(L1)), np.maximum(np.abs(lt0), np.abs(lt1)))
    tf = tol * np.maximum(fm, 1.0)
    good &= (L0 >= 2.0 * tf) & (L1 >= 2.0 * tf)
    # the labels' slips (unit rows of the velocity): decisive, in the desired senses
    u0 = (fx[0] * Vx + fy[0] * Vy + fq[0] * Vq) / Lf[0]
    u1 = (fx[1] * Vx + fy[1] * Vy + fq[1] * Vq) / Lf[1]
    good &= (u0 if i == 0 else -u0) >= 2.0 * tv
    good &= (u1 if j == 0 else -u1) >= 2.0 * tv
    # the solution's values stay finite in physical units (else the fast path falls back)
    fs = s * beta
    good &= np.isfinite(m * s) & np.isfinite(fm * fs)
    return good
