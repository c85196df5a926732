"""The fast path's mode systems: one contact and two contacts solved on plain floats, closed forms with
determinant bounds first and the generic exact test where they cannot decide (:mod:`synth.forward.fast`)."""

from __future__ import annotations

import math

from synth.forward.fast_results import _INF, _SQ3, _Cand, _Ctx, _Fallback, _finish
from synth.forward.results import Prediction

#: ``False``: the closed forms never decide by their determinant bounds, every assignment goes to
#: the generic :func:`_exact` (for tests of that path).
_CHEAP = True

_UNIT = 1.0 - 1e-9


def _wmul(Wh: tuple[float, ...], c: tuple[float, ...]) -> tuple[float, float, float, float, float, float]:
    """``(Wh n', Wh v_f)`` of one contact."""
    w00, w01, w02, w11, w12, w22 = Wh
    ax, ay, aq, fx, fy, fq = c[0], c[1], c[2], c[3], c[4], c[5]
    return (w00 * ax + w01 * ay + w02 * aq, w01 * ax + w11 * ay + w12 * aq, w02 * ax + w12 * ay + w22 * aq,
            w00 * fx + w01 * fy + w02 * fq, w01 * fx + w11 * fy + w12 * fq, w02 * fx + w12 * fy + w22 * fq)


def _test(tmin: float, U: float, reg: float, ctx: _Ctx) -> bool:
    """The reference's verdict on an assignment whose smallest test value is ``tmin``, given the
    bound ``U`` (``>= sqrt 3 max(1, |row|_2)`` of its test rows) and ``reg`` (``>=`` the row sums
    of its normalized inverse, divided by ``|Wh|_1``)."""
    tol = ctx.tol
    if U > ctx.lim or reg * ctx.wnorm > ctx.lim:
        raise _Fallback("ill-conditioned mode system")
    if tmin >= -0.5 * tol:
        return True
    if tmin < -ctx.crej * tol * U:
        return False
    raise _Fallback("a test value near its threshold")


def _exact(code: tuple[int, ...], ctx: _Ctx, Wh: tuple[float, ...], vh: tuple[float, float, float]) -> bool:
    """The verdict on assignment ``code`` with the bounds from its explicit inverse (generic, slow).

    Used when the determinant bound of the closed forms cannot decide. With the rows
    ``R = (n'_0, v_f_0, ...)``: ``G = R Wh R^T``, ``a = R vh``.
    """
    K = len(code)
    D = 2 * K
    vec = [ctx.cs[k][3 * i:3 * i + 3] for k in range(K) for i in range(2)]
    E = [[u[0] * w[0] + u[1] * w[1] + u[2] * w[2] for w in vec] for u in vec]  # Euclidean Gram of R
    w00, w01, w02, w11, w12, w22 = Wh
    Wv = [(w00 * u[0] + w01 * u[1] + w02 * u[2], w01 * u[0] + w11 * u[1] + w12 * u[2],
           w02 * u[0] + w12 * u[1] + w22 * u[2]) for u in vec]
    G = [[u[0] * w[0] + u[1] * w[1] + u[2] * w[2] for w in Wv] for u in vec]
    a = [u[0] * vh[0] + u[1] * vh[1] + u[2] * vh[2] for u in vec]
    Lr = [math.sqrt(E[r][r]) for r in range(D)]
    rows: list[int] = []
    cols: list[list[float]] = []  # column coefficients over the rows of R
    for k, ck in enumerate(code):
        if ck == 0:
            continue
        c = [0.0] * D
        c[2 * k] = 1.0
        if ck == 1:
            e = [0.0] * D
            e[2 * k + 1] = 1.0
            rows += [2 * k, 2 * k + 1]
            cols += [c, e]
        else:
            c[2 * k + 1] = -ctx.cs[k][6] if ck == 2 else ctx.cs[k][6]
            rows.append(2 * k)
            cols.append(c)
    m = len(cols)
    GC = [[sum(G[r][q] * col[q] for q in range(D)) for r in range(D)] for col in cols]  # GC[j][r] = R_r Wh c_j
    Lc = [math.sqrt(sum(col[q] * col[r] * E[q][r] for q in range(D) for r in range(D))) for col in cols]
    inv = _inverse([[GC[j][rows[i]] for j in range(m)] for i in range(m)])
    z = [-sum(inv[j][i] * a[rows[i]] for i in range(m)) for j in range(m)]
    ell = [sum(abs(inv[j][i]) * Lr[rows[i]] for i in range(m)) for j in range(m)]
    reg = max([Lc[j] * ell[j] for j in range(m)], default=0.0)
    tests: list[float] = []
    bounds = [1.0]
    j = 0
    for k, ck in enumerate(code):
        if ck == 0:
            r = 2 * k
            tests.append((a[r] + sum(GC[i][r] * z[i] for i in range(m))) / Lr[r])
            bounds.append(1.0 + sum(abs(GC[i][r]) * ell[i] for i in range(m)) / Lr[r])
            continue
        tests.append(z[j])
        bounds.append(ell[j])
        if ck == 1:
            mu = ctx.cs[k][6]
            tests += [mu * z[j] - z[j + 1], mu * z[j] + z[j + 1]]
            bounds.append(mu * ell[j] + ell[j + 1])
            j += 2
        else:
            r = 2 * k + 1
            sl = (a[r] + sum(GC[i][r] * z[i] for i in range(m))) / Lr[r]
            tests.append(sl if ck == 2 else -sl)
            bounds.append(1.0 + sum(abs(GC[i][r]) * ell[i] for i in range(m)) / Lr[r])
            j += 1
    return _test(min(tests), _SQ3 * max(bounds), reg, ctx)


def _inverse(M: list[list[float]]) -> list[list[float]]:
    """Inverse of a small square matrix by Gauss-Jordan elimination with partial pivoting."""
    m = len(M)
    A = [list(r) + [1.0 if i == j else 0.0 for j in range(m)] for i, r in enumerate(M)]
    for c in range(m):
        p = max(range(c, m), key=lambda i: abs(A[i][c]))
        if A[p][c] == 0.0:
            raise _Fallback("a singular mode system")
        A[c], A[p] = A[p], A[c]
        piv = A[c][c]
        A[c] = [x / piv for x in A[c]]
        for i in range(m):
            if i != c and A[i][c] != 0.0:
                f = A[i][c]
                A[i] = [x - f * y for x, y in zip(A[i], A[c], strict=True)]
    return [r[m:] for r in A]


def _one(Wh: tuple[float, ...], vh: tuple[float, float, float], ctx: _Ctx) -> Prediction:
    """One contact: separate (no unknowns), stick (2x2), slide+ / slide- (1x1)."""
    tol, wnorm = ctx.tol, ctx.wnorm
    c = ctx.cs[0]
    Ln, Lf = ctx.ln[0], ctx.lf[0]
    nx, ny, nq, fx, fy, fq, mu = c
    Wnx, Wny, Wnq, Wfx, Wfy, Wfq = _wmul(Wh, c)
    vhx, vhy, vhq = vh
    an = nx * vhx + ny * vhy + nq * vhq
    af = fx * vhx + fy * vhy + fq * vhq
    gnn = nx * Wnx + ny * Wny + nq * Wnq
    gnf = nx * Wfx + ny * Wfy + nq * Wfq
    gff = fx * Wfx + fy * Wfy + fq * Wfq
    half = -0.5 * tol
    tU = _SQ3 * tol * ctx.crej
    qlim = ctx.lim / _SQ3 if _CHEAP else -1.0
    mum = 1.0 + mu
    A1 = (wnorm if wnorm > mum else mum) * Ln * (Ln + mu * Lf)  # |n' -+ mu v_f| <= |n'| + mu |v_f|
    A2 = 2.0 * wnorm * (2.0 * wnorm if 2.0 * wnorm > mum else mum) * (Ln * Lf) ** 2
    cands: list[_Cand] = []
    # separate: V = vh
    t = an / Ln
    if t >= half or (t >= -tU and _test(t, _SQ3, 0.0, ctx)):
        cands.append((0, vh, [0.0], [0.0], (0,), t))
    # stick: 2x2 in (lam_n, lam_t)
    det = gnn * gff - gnf * gnf
    lnn = (gnf * af - gff * an) / det
    ltt = (gnf * an - gnn * af) / det
    q = 1.0 + A2 / (det if det > 0.0 else -det)
    t1 = mu * lnn
    cm, cp = t1 - ltt, t1 + ltt
    if q <= qlim:
        thr = -tU * q
        ok = lnn >= thr and cm >= thr and cp >= thr and (
            (lnn >= half and cm >= half and cp >= half) or _exact((1,), ctx, Wh, vh))
    else:
        ok = _exact((1,), ctx, Wh, vh)
    if ok:
        cands.append((1, (vhx + lnn * Wnx + ltt * Wfx, vhy + lnn * Wny + ltt * Wfy, vhq + lnn * Wnq + ltt * Wfq),
                      [lnn], [ltt], (1,), _INF))
    # slide+ / slide-: 1x1 along n' -+ mu v_f
    for code, sg in ((2, -mu), (3, mu)):
        al = gnn + sg * gnf
        lam = -an / al
        slip = (af + (gnf + sg * gff) * lam) / Lf
        if code == 3:
            slip = -slip
        q = 1.0 + A1 / (al if al > 0.0 else -al)
        if q <= qlim:
            thr = -tU * q
            ok = lam >= thr and slip >= thr and ((lam >= half and slip >= half) or _exact((code,), ctx, Wh, vh))
        else:
            ok = _exact((code,), ctx, Wh, vh)
        if ok:
            cands.append((code, (vhx + lam * (Wnx + sg * Wfx), vhy + lam * (Wny + sg * Wfy),
                                 vhq + lam * (Wnq + sg * Wfq)), [lam], [sg * lam], (code,), slip))
    return _finish(cands, None, ctx)


def _two(Wh: tuple[float, ...], vh: tuple[float, float, float], ctx: _Ctx) -> Prediction:
    """Two contacts: the 15 regular assignments in closed form; the sticking pair in :func:`_finish`."""
    tol, wnorm = ctx.tol, ctx.wnorm
    vhx, vhy, vhq = vh
    c0, c1 = ctx.cs
    n0x, n0y, n0q, f0x, f0y, f0q, mu0 = c0
    n1x, n1y, n1q, f1x, f1y, f1q, mu1 = c1
    w00, w01, w02, w11, w12, w22 = Wh
    Wn0x = w00 * n0x + w01 * n0y + w02 * n0q
    Wn0y = w01 * n0x + w11 * n0y + w12 * n0q
    Wn0q = w02 * n0x + w12 * n0y + w22 * n0q
    Wf0x = w00 * f0x + w01 * f0y + w02 * f0q
    Wf0y = w01 * f0x + w11 * f0y + w12 * f0q
    Wf0q = w02 * f0x + w12 * f0y + w22 * f0q
    Wn1x = w00 * n1x + w01 * n1y + w02 * n1q
    Wn1y = w01 * n1x + w11 * n1y + w12 * n1q
    Wn1q = w02 * n1x + w12 * n1y + w22 * n1q
    Wf1x = w00 * f1x + w01 * f1y + w02 * f1q
    Wf1y = w01 * f1x + w11 * f1y + w12 * f1q
    Wf1q = w02 * f1x + w12 * f1y + w22 * f1q
    Ln0, Ln1 = ctx.ln
    Lf0, Lf1 = ctx.lf
    an0 = n0x * vhx + n0y * vhy + n0q * vhq
    af0 = f0x * vhx + f0y * vhy + f0q * vhq
    an1 = n1x * vhx + n1y * vhy + n1q * vhq
    af1 = f1x * vhx + f1y * vhy + f1q * vhq
    # Gram entries under Wh (symmetric).
    g00 = n0x * Wn0x + n0y * Wn0y + n0q * Wn0q  # n0 n0
    g01 = n0x * Wf0x + n0y * Wf0y + n0q * Wf0q  # n0 f0
    g11 = f0x * Wf0x + f0y * Wf0y + f0q * Wf0q  # f0 f0
    g22 = n1x * Wn1x + n1y * Wn1y + n1q * Wn1q  # n1 n1
    g23 = n1x * Wf1x + n1y * Wf1y + n1q * Wf1q  # n1 f1
    g33 = f1x * Wf1x + f1y * Wf1y + f1q * Wf1q  # f1 f1
    g02 = n0x * Wn1x + n0y * Wn1y + n0q * Wn1q  # n0 n1
    g03 = n0x * Wf1x + n0y * Wf1y + n0q * Wf1q  # n0 f1
    g12 = f0x * Wn1x + f0y * Wn1y + f0q * Wn1q  # f0 n1
    g13 = f0x * Wf1x + f0y * Wf1y + f0q * Wf1q  # f0 f1
    # The sticking pair: the reference's rank test on n'_0, v_f_0, n'_1, v_f_1 (sigma_3 of its
    # normalized 4x4 system, >= (mx / 4)^2 / 3 for any normalized 3x3 minor mx, against
    # tol |Wh|_1), first with the two minors containing n'_0 and v_f_0.
    px, py, pq = n0y * f0q - n0q * f0y, n0q * f0x - n0x * f0q, n0x * f0y - n0y * f0x
    m1 = (n1x * px + n1y * py + n1q * pq) / Ln1
    m2 = (f1x * px + f1y * py + f1q * pq) / Lf1
    if m1 < 0.0:
        m1 = -m1
    if m2 > m1:
        m1 = m2
    elif -m2 > m1:
        m1 = -m2
    m1 /= Ln0 * Lf0
    if m1 * m1 <= 48e3 * tol * wnorm:
        _pair_rank(ctx)
    cands: list[_Cand] = []
    half = -0.5 * tol
    tU = _SQ3 * tol * ctx.crej
    qlim = ctx.lim / _SQ3 if _CHEAP else -1.0
    mum = 1.0 + (mu0 if mu0 > mu1 else mu1)
    A1 = wnorm if wnorm > mum else mum
    A2 = 2.0 * wnorm * (2.0 * wnorm if 2.0 * wnorm > mum else mum)
    A3 = 6.0 * wnorm * wnorm * (3.0 * wnorm if 3.0 * wnorm > mum else mum)
    Le0, Le1 = Ln0 + mu0 * Lf0, Ln1 + mu1 * Lf1  # >= |n' -+ mu v_f|

    # (separate, separate)
    t0, t1 = an0 / Ln0, an1 / Ln1
    t = t0 if t0 < t1 else t1
    if t >= half or (t >= -tU and _test(t, _SQ3, 0.0, ctx)):
        cands.append((0, vh, [0.0, 0.0], [0.0, 0.0], (0, 0), t))

    # Contact k active with l separated, and k sticking with l sliding (Schur complement of the
    # sticking block). x_nn = n_l.Wh n_k, x_nf = n_l.Wh f_k, x_fn = f_l.Wh n_k, x_ff = f_l.Wh f_k.
    for k in (0, 1):
        if k == 0:
            mk, ank, afk, Lnk, Lfk, gnn, gnf, gff, Lek = mu0, an0, af0, Ln0, Lf0, g00, g01, g11, Le0
            Wnx, Wny, Wnq, Wfx, Wfy, Wfq = Wn0x, Wn0y, Wn0q, Wf0x, Wf0y, Wf0q
            ml, anl, afl, Lnl, Lfl, hnn, hnf, hff, Lel = mu1, an1, af1, Ln1, Lf1, g22, g23, g33, Le1
            Vlx, Vly, Vlq, Ulx, Uly, Ulq = Wn1x, Wn1y, Wn1q, Wf1x, Wf1y, Wf1q
            x_nn, x_nf, x_fn, x_ff = g02, g12, g03, g13
        else:
            mk, ank, afk, Lnk, Lfk, gnn, gnf, gff, Lek = mu1, an1, af1, Ln1, Lf1, g22, g23, g33, Le1
            Wnx, Wny, Wnq, Wfx, Wfy, Wfq = Wn1x, Wn1y, Wn1q, Wf1x, Wf1y, Wf1q
            ml, anl, afl, Lnl, Lfl, hnn, hnf, hff, Lel = mu0, an0, af0, Ln0, Lf0, g00, g01, g11, Le0
            Vlx, Vly, Vlq, Ulx, Uly, Ulq = Wn0x, Wn0y, Wn0q, Wf0x, Wf0y, Wf0q
            x_nn, x_nf, x_fn, x_ff = g02, g03, g12, g13
        # k sticking, l separated (2x2)
        det = gnn * gff - gnf * gnf
        lnn = (gnf * afk - gff * ank) / det
        ltt = (gnf * ank - gnn * afk) / det
        gapl = anl + x_nn * lnn + x_nf * ltt  # n_l . v_o with l separated
        tg = gapl / Lnl
        PP = (Lnk * Lfk) ** 2
        ad = det if det > 0.0 else -det
        q = 1.0 + A2 * PP / ad
        if q <= qlim:
            thr = -tU * q
            ok = False
            if lnn >= thr:
                t = mk * lnn
                cm, cp = t - ltt, t + ltt
                ok = cm >= thr and cp >= thr and tg >= thr and (
                    (lnn >= half and cm >= half and cp >= half and tg >= half)
                    or _exact((1, 0) if k == 0 else (0, 1), ctx, Wh, vh))
        else:
            ok = _exact((1, 0) if k == 0 else (0, 1), ctx, Wh, vh)
        if ok:
            V = (vhx + lnn * Wnx + ltt * Wfx, vhy + lnn * Wny + ltt * Wfy, vhq + lnn * Wnq + ltt * Wfq)
            if k == 0:
                cands.append((4, V, [lnn, 0.0], [ltt, 0.0], (1, 0), tg))
            else:
                cands.append((1, V, [0.0, lnn], [0.0, ltt], (0, 1), tg))
        # k sliding, l separated (1x1)
        A1k = A1 * Lnk * Lek
        for code, sg in ((2, -mk), (3, mk)):
            al = gnn + sg * gnf
            lam = -ank / al
            q = 1.0 + A1k / (al if al > 0.0 else -al)
            if q <= qlim:
                thr = -tU * q
                if lam < thr:
                    continue
                slip = (afk + (gnf + sg * gff) * lam) / Lfk
                if code == 3:
                    slip = -slip
                if slip < thr:
                    continue
                gl = (anl + (x_nn + sg * x_nf) * lam) / Lnl
                if gl < thr:
                    continue
                if not (lam >= half and slip >= half and gl >= half) and not _exact(
                        (code, 0) if k == 0 else (0, code), ctx, Wh, vh):
                    continue
                marg: float | None = slip if slip < gl else gl
            elif not _exact((code, 0) if k == 0 else (0, code), ctx, Wh, vh):
                continue
            else:
                marg = None
            V = (vhx + lam * (Wnx + sg * Wfx), vhy + lam * (Wny + sg * Wfy), vhq + lam * (Wnq + sg * Wfq))
            if k == 0:
                cands.append((4 * code, V, [lam, 0.0], [sg * lam, 0.0], (code, 0), marg))
            else:
                cands.append((code, V, [0.0, lam], [0.0, sg * lam], (0, code), marg))
        # k sticking, l sliding (3x3): [[A, b], [c^T, d]] with A the sticking block, the row
        # c = (x_nn, x_nf) and the column b = A (wn + sg wf) of e_l = n'_l + sg v_f_l; the Schur
        # complement S = d - c.(wn + sg wf) = Sn + sg Sf.
        wn0 = (gff * x_nn - gnf * x_nf) / det
        wn1 = (gnn * x_nf - gnf * x_nn) / det
        wf0 = (gff * x_fn - gnf * x_ff) / det
        wf1 = (gnn * x_ff - gnf * x_fn) / det
        Sn = hnn - x_nn * wn0 - x_nf * wn1
        Sf = hnf - x_nn * wf0 - x_nf * wf1
        A3k = A3 * PP * Lnl * Lel / ad
        for code, sg in ((2, -ml), (3, ml)):
            S = Sn + sg * Sf
            y = -gapl / S
            q = 1.0 + A3k / (S if S > 0.0 else -S)
            x0 = x1 = 0.0
            if q <= qlim:
                thr = -tU * q
                if y < thr:
                    continue
                x0 = lnn - (wn0 + sg * wf0) * y
                if x0 < thr:
                    continue
                x1 = ltt - (wn1 + sg * wf1) * y
                t = mk * x0
                cm, cp = t - x1, t + x1
                if cm < thr or cp < thr:
                    continue
                slip = (afl + x_fn * x0 + x_ff * x1 + (hnf + sg * hff) * y) / Lfl
                if code == 3:
                    slip = -slip
                if slip < thr:
                    continue
                if not (y >= half and x0 >= half and cm >= half and cp >= half and slip >= half) and not _exact(
                        (1, code) if k == 0 else (code, 1), ctx, Wh, vh):
                    continue
                marg = slip
            else:
                if not _exact((1, code) if k == 0 else (code, 1), ctx, Wh, vh):
                    continue
                x0 = lnn - (wn0 + sg * wf0) * y
                x1 = ltt - (wn1 + sg * wf1) * y
                marg = None
            V = (vhx + x0 * Wnx + x1 * Wfx + y * (Vlx + sg * Ulx), vhy + x0 * Wny + x1 * Wfy + y * (Vly + sg * Uly),
                 vhq + x0 * Wnq + x1 * Wfq + y * (Vlq + sg * Ulq))
            if k == 0:
                cands.append((4 + code, V, [x0, y], [x1, sg * y], (1, code), marg))
            else:
                cands.append((4 * code + 1, V, [y, x0], [sg * y, x1], (code, 1), marg))

    # Both sliding (2x2 in lam_n0, lam_n1).
    P2 = A2 * Ln0 * Le0 * Ln1 * Le1
    for code0, s0 in ((2, -mu0), (3, mu0)):
        a0 = g00 + s0 * g01
        b10 = g02 + s0 * g12  # n1 . Wh e0
        e0f0 = g01 + s0 * g11  # f0 . Wh e0
        e0f1 = g03 + s0 * g13  # f1 . Wh e0
        for code1, s1 in ((2, -mu1), (3, mu1)):
            a1 = g22 + s1 * g23
            b01 = g02 + s1 * g03  # n0 . Wh e1
            det = a0 * a1 - b01 * b10
            l0 = (b01 * an1 - a1 * an0) / det
            q = 1.0 + P2 / (det if det > 0.0 else -det)
            if q <= qlim:
                thr = -tU * q
                if l0 < thr:
                    continue
                l1 = (b10 * an0 - a0 * an1) / det
                if l1 < thr:
                    continue
                sl0 = (af0 + e0f0 * l0 + (g12 + s1 * g13) * l1) / Lf0
                if code0 == 3:
                    sl0 = -sl0
                if sl0 < thr:
                    continue
                sl1 = (af1 + e0f1 * l0 + (g23 + s1 * g33) * l1) / Lf1
                if code1 == 3:
                    sl1 = -sl1
                if sl1 < thr:
                    continue
                if not (l0 >= half and l1 >= half and sl0 >= half and sl1 >= half) and not _exact(
                        (code0, code1), ctx, Wh, vh):
                    continue
                marg = sl0 if sl0 < sl1 else sl1
            else:
                if not _exact((code0, code1), ctx, Wh, vh):
                    continue
                l1 = (b10 * an0 - a0 * an1) / det
                marg = None
            V = (vhx + l0 * (Wn0x + s0 * Wf0x) + l1 * (Wn1x + s1 * Wf1x),
                 vhy + l0 * (Wn0y + s0 * Wf0y) + l1 * (Wn1y + s1 * Wf1y),
                 vhq + l0 * (Wn0q + s0 * Wf0q) + l1 * (Wn1q + s1 * Wf1q))
            cands.append((4 * code0 + code1, V, [l0, l1], [s0 * l0, s1 * l1], (code0, code1), marg))

    return _finish(cands, vh, ctx)


def _pair_rank(ctx: _Ctx) -> None:
    """The reference's rank test of the sticking pair with every 3x3 minor; raise when in doubt."""
    (ax, ay, aq, ex, ey, eq, _), (bx, by, bq, fx, fy, fq, _) = ctx.cs
    La, Lb = ctx.ln
    Le, Lf = ctx.lf
    ux, uy, uq = ey * fq - eq * fy, eq * fx - ex * fq, ex * fy - ey * fx  # f0 x f1
    px, py, pq = ay * bq - aq * by, aq * bx - ax * bq, ax * by - ay * bx  # n0 x n1
    mx = max(abs(bx * ux + by * uy + bq * uq) / (Lb * Le * Lf), abs(ax * ux + ay * uy + aq * uq) / (La * Le * Lf),
             abs(fx * px + fy * py + fq * pq) / (La * Lb * Lf), abs(ex * px + ey * py + eq * pq) / (La * Lb * Le))
    if (0.25 * mx) ** 2 / 3.0 <= 1e3 * ctx.tol * ctx.wnorm:
        raise _Fallback("sticking pair: n', v_f of the two contacts nearly span a plane")


