"""The fast path's shared parts: the per-call context, candidate solutions, and how candidates become a
:class:`~synth.forward.results.Prediction` (grouping, labels, the statically indeterminate two-stick family), with
the same results as the reference (:mod:`synth.forward.fast`)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from synth.forward.results import GROUP_FACTOR, Prediction, Solution

_INF = math.inf


# A candidate: (mode index 4 code0 + code1, scaled V, scaled lam_n, scaled lam_t, codes, margin; see _finish).
_Cand = tuple[int, tuple[float, float, float], list[float], list[float], tuple[int, ...], float | None]


class _Fallback(Exception):
    """The fast path cannot decide this case exactly as the reference would."""


_SOLUTION_FIELDS = ("v_o", "modes", "lam_n", "lam_t", "reaction", "indeterminate", "lam_n_range", "lam_t_range",
                    "v_o_range", "normal_speed", "sliding_speed", "residual")


# Results are built by filling the frozen dataclasses' __dict__ (what their __init__ does, at a
# third of the cost), when their fields are exactly the expected ones; else by the constructors.
_DIRECT = (tuple(f.name for f in dataclasses.fields(Solution)) == _SOLUTION_FIELDS
           and tuple(f.name for f in dataclasses.fields(Prediction)) == ("status", "solutions")
           and not hasattr(Solution, "__slots__") and not hasattr(Solution, "__post_init__")
           and not hasattr(Prediction, "__slots__") and not hasattr(Prediction, "__post_init__"))


_new = object.__new__


_setattr = object.__setattr__


def _make_solution(v_o: Any, modes: tuple[str, ...], lam_n: Any, lam_t: Any, reaction: Any, indeterminate: bool,
                   lam_n_range: Any, lam_t_range: Any, v_o_range: Any, normal_speed: Any, sliding_speed: Any,
                   residual: float) -> Solution:
    """``Solution(...)`` with all twelve fields."""
    if _DIRECT:
        sol = _new(Solution)
        _setattr(sol, "__dict__", {
            "v_o": v_o, "modes": modes, "lam_n": lam_n, "lam_t": lam_t, "reaction": reaction,
            "indeterminate": indeterminate, "lam_n_range": lam_n_range, "lam_t_range": lam_t_range,
            "v_o_range": v_o_range, "normal_speed": normal_speed, "sliding_speed": sliding_speed,
            "residual": residual})
        return sol
    return Solution(v_o, modes, lam_n, lam_t, reaction, indeterminate, lam_n_range, lam_t_range, v_o_range,
                    normal_speed, sliding_speed, residual)


def _make_prediction(status: str, sols: tuple[Solution, ...]) -> Prediction:
    """``Prediction(status, sols)``."""
    if _DIRECT:
        pred = _new(Prediction)
        _setattr(pred, "__dict__", {"status": status, "solutions": sols})
        return pred
    return Prediction(status, sols)


class _Ctx:
    """Per-call data shared by the enumeration and the result builders."""

    __slots__ = ("Bl", "crej", "cs", "fs", "lf", "lim", "ln", "s", "status_only", "tol", "v", "wnorm")

    def __init__(self, Bl: list[list[float]], cs: list[tuple[float, float, float, float, float, float, float]],
                 ln: list[float], lf: list[float], s: float, fs: float, tol: float, v: tuple[float, float, float],
                 wnorm: float, crej: float, status_only: bool = False) -> None:
        self.Bl, self.cs, self.ln, self.lf, self.s, self.fs, self.tol, self.v = Bl, cs, ln, lf, s, fs, tol, v
        self.wnorm, self.crej, self.lim = wnorm, crej, 1e-4 / tol
        #: Decide everything the result depends on (labels, overflow), but build no arrays: the solutions are
        #: None (:func:`synth.forward.fast.predict_status_floats`).
        self.status_only = status_only


def _mode(x: float, tf: float, sl: float, tv: float) -> str:
    """The reference's label of one contact (``lam_n`` against ``tf``, unit slip against ``tv``)."""
    if 0.5 * tf < x < 2.0 * tf:
        raise _Fallback("normal force near the separation threshold")
    if x <= tf:
        return "separate"
    m = sl if sl >= 0.0 else -sl
    if 0.5 * tv < m < 2.0 * tv:
        raise _Fallback("sliding speed near the sticking threshold")
    return "stick" if m <= tv else "slide+" if sl > 0 else "slide-"


def _solution(V: tuple[float, float, float], m: float, ln: list[float], lt: list[float], ctx: _Ctx,
              rng: list[float] | None = None) -> Solution:
    """A :class:`Solution` in physical units from the scaled velocity (``m = |V|_inf``) and forces,
    labelled as the reference labels it (``lam_n <= tf`` -> separate; ``|v_f.v_o| <= tv`` -> stick;
    else the sign of the slip)."""
    s, fs, tol = ctx.s, ctx.fs, ctx.tol
    Vx, Vy, Vq = V
    tv = tol * m if m > 1.0 else tol
    vox, voy, voq = Vx * s, Vy * s, Vq * s
    if len(ln) == 1:
        nx, ny, nq, fx, fy, fq, _ = ctx.cs[0]
        a, b = ln[0], lt[0]
        t = a if a >= 0.0 else -a
        u = b if b >= 0.0 else -b
        if u > t:
            t = u
        sl = fx * Vx + fy * Vy + fq * Vq
        modes: tuple[str, ...] = (_mode(a, tol * t if t > 1.0 else tol, sl / ctx.lf[0], tv),)
        a *= fs
        b *= fs
        rx, ry, rq = nx * a + fx * b, ny * a + fy * b, nq * a + fq * b
        vals = [vox, voy, voq, a, b, rx, ry, rq, (nx * Vx + ny * Vy + nq * Vq) * s, sl * s]
        K = 1
    else:
        (nx, ny, nq, fx, fy, fq, _), (mx, my, mq, ex, ey, eq, _) = ctx.cs
        a, c = ln
        b, d = lt
        t = a if a >= 0.0 else -a
        u = b if b >= 0.0 else -b
        if u > t:
            t = u
        u = c if c >= 0.0 else -c
        if u > t:
            t = u
        u = d if d >= 0.0 else -d
        if u > t:
            t = u
        tf = tol * t if t > 1.0 else tol
        sl0 = fx * Vx + fy * Vy + fq * Vq
        sl1 = ex * Vx + ey * Vy + eq * Vq
        lf0, lf1 = ctx.lf
        modes = (_mode(a, tf, sl0 / lf0, tv), _mode(c, tf, sl1 / lf1, tv))
        a *= fs
        b *= fs
        c *= fs
        d *= fs
        rx = nx * a + mx * c + fx * b + ex * d
        ry = ny * a + my * c + fy * b + ey * d
        rq = nq * a + mq * c + fq * b + eq * d
        vals = [vox, voy, voq, a, c, b, d, rx, ry, rq, (nx * Vx + ny * Vy + nq * Vq) * s,
                (mx * Vx + my * Vy + mq * Vq) * s, sl0 * s, sl1 * s]
        K = 2
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = ctx.Bl
    vx, vy, vq = ctx.v
    dx, dy, dq = vx - vox, vy - voy, vq - voq
    ux = b00 * dx + b01 * dy + b02 * dq + rx
    uy = b10 * dx + b11 * dy + b12 * dq + ry
    uq = b20 * dx + b21 * dy + b22 * dq + rq
    res = _hypot(ux, uy, uq)
    if not res < _INF or not all(map(_isfinite, vals)):  # an overflow (huge B or v_c): the reference reports it
        raise _Fallback("a velocity or force overflows")
    if ctx.status_only and rng is None:
        return None  # type: ignore[return-value]
    if rng is None:
        arr = np.array(vals)
        if K == 1:
            return _make_solution(arr[:3], modes, arr[3:4], arr[4:5], arr[5:8], False, None, None, None,
                                  arr[8:9], arr[9:10], res)
        return _make_solution(arr[:3], modes, arr[3:5], arr[5:7], arr[7:10], False, None, None, None,
                              arr[10:12], arr[12:14], res)
    vals += [x * fs for x in rng]  # (lo, hi) of lam_n_0, lam_n_1, lam_t_0, lam_t_1 (two contacts)
    if not all(map(_isfinite, (x * fs for x in rng if -_INF < x < _INF))):
        raise _Fallback("a force range overflows")
    arr = np.array(vals)
    return _make_solution(arr[:3], modes, arr[3:5], arr[5:7], arr[7:10], True, arr[14:18].reshape(2, 2),
                          arr[18:22].reshape(2, 2), None, arr[10:12], arr[12:14], res)


def _exactness(V: tuple[float, float, float], code: tuple[int, ...], tv: float, ctx: _Ctx) -> bool:
    """Whether the modes the reference infers from ``V`` are ``code`` (its *exact* candidates);
    raise when that is in doubt. Only the speeds ``code`` does not force to zero are examined (the
    others are zero to rounding, as the bounds on the assignment's system guarantee)."""
    Vx, Vy, Vq = V
    lo, hi = 0.5 * tv, 2.0 * tv
    ln, lf, cs = ctx.ln, ctx.lf, ctx.cs
    ex = True
    for k in range(len(code)):
        c = cs[k]
        ck = code[k]
        if ck == 0:
            x = (c[0] * Vx + c[1] * Vy + c[2] * Vq) / ln[k]
        elif ck == 2:
            x = (c[3] * Vx + c[4] * Vy + c[5] * Vq) / lf[k]
        elif ck == 3:
            x = -(c[3] * Vx + c[4] * Vy + c[5] * Vq) / lf[k]
        else:
            continue
        if x < lo:
            ex = False
        elif x <= hi:
            raise _Fallback("a separating or sliding speed near zero")
    return ex


def _finish(cands: list[_Cand], pair: tuple[float, float, float] | None, ctx: _Ctx) -> Prediction:
    """Group the accepted assignments as the reference does and build the result.

    ``cands``: the accepted regular assignments ``(index, V, lam_n, lam_t, modes, margin)``, the
    margin being the smallest separating or sliding speed their modes require (unit rows; ``None``:
    examine ``V``). The reference groups candidates whose velocities are within
    ``GROUP_FACTOR tol max(1, |V|_inf)`` of a group's first member, and reports per group the
    first *exact* member (the modes implied by its velocity are its own): decisively exact when
    the margin exceeds ``2 tv``, decisively not when it is below ``tv / 2``. A group without an
    exact member, or any of these decisions within a factor 2 of its threshold: fall back.

    ``pair``: for two contacts, the scaled command ``vh``; the sticking pair is then a candidate
    with zero velocity. Regular candidates with zero velocity (to rounding) are the ends of the
    pair's force family: the reference groups them with the pair and reports the family
    (:func:`_stick_stick`). Conversely, a family with admissible forces (exactly or within the
    reference's slack) always has such an end among the accepted candidates unless a test was in
    doubt (the rejection thresholds are set for this), so without one the pair contributes nothing
    and its family is not computed.
    """
    tol = ctx.tol
    g = GROUP_FACTOR * tol
    if len(cands) == 1:  # the common case, without grouping
        c = cands[0]
        Vx, Vy, Vq = c[1]
        m = Vx if Vx >= 0.0 else -Vx
        t = Vy if Vy >= 0.0 else -Vy
        if t > m:
            m = t
        t = Vq if Vq >= 0.0 else -Vq
        if t > m:
            m = t
        marg = c[5]
        if m > 2.0 * g or pair is None:
            tv = tol * m if m > 1.0 else tol
            if marg is None:
                ex = _exactness(c[1], c[4], tv, ctx)
            elif marg > 2.0 * tv:
                ex = True
            elif marg < 0.5 * tv:
                ex = False
            else:
                raise _Fallback("a separating or sliding speed near zero")
            if not ex:
                raise _Fallback("a group of candidates without an exact member")
            return _make_prediction("unique", (_solution(c[1], m, c[2], c[3], ctx),))
    first = 5
    nzero = 0
    if len(cands) > 1:
        cands.sort(key=lambda c: c[0])
    groups: list[list[tuple[_Cand, float]]] = []
    for c in cands:
        Vx, Vy, Vq = c[1]
        m = Vx if Vx >= 0.0 else -Vx
        t = Vy if Vy >= 0.0 else -Vy
        if t > m:
            m = t
        t = Vq if Vq >= 0.0 else -Vq
        if t > m:
            m = t
        if pair is not None and m <= 2.0 * g:
            if m > 0.05 * tol:  # below, the implied modes are decisively (stick, stick)
                raise _Fallback("a candidate velocity near zero (the sticking pair's)")
            if c[0] < first:
                first = c[0]
            nzero += 1
            continue
        lim = g * m if m > 1.0 else g  # the reference's grouping distance for this candidate
        for grp in groups:
            W = grp[0][0][1]
            d = Vx - W[0]
            e = d if d >= 0.0 else -d
            d = Vy - W[1]
            if d > e:
                e = d
            elif -d > e:
                e = -d
            d = Vq - W[2]
            if d > e:
                e = d
            elif -d > e:
                e = -d
            if e <= 0.5 * lim:
                grp.append((c, m))
                break
            if e <= 2.0 * lim:
                raise _Fallback("two candidate velocities near the grouping distance")
        else:
            groups.append([(c, m)])
    out: list[tuple[int, Solution]] = []
    for grp in groups:
        for c, m in grp:
            tv = tol * m if m > 1.0 else tol
            marg = c[5]
            if marg is None:
                ex = _exactness(c[1], c[4], tv, ctx)
            elif marg > 2.0 * tv:
                ex = True
            elif marg < 0.5 * tv:
                ex = False
            else:
                raise _Fallback("a separating or sliding speed near zero")
            if ex:
                out.append((grp[0][0][0], _solution(c[1], m, c[2], c[3], ctx)))
                break
        else:
            raise _Fallback("a group of candidates without an exact member")
    if nzero:
        assert pair is not None
        family = _stick_stick(pair, ctx)
        if family is None:
            raise _Fallback("zero-velocity candidates without admissible sticking forces (tolerance corner)")
        lam, rng = family
        out.append((first, _solution(_ZERO3, 0.0, lam[:2], lam[2:], ctx, rng)))
    if len(out) > 1:
        out.sort(key=lambda t: t[0])
        return _make_prediction("ambiguous", tuple(sol for _, sol in out))
    if out:
        return _make_prediction("unique", (out[0][1],))
    return _make_prediction("none", ())


_SQ3 = math.sqrt(3.0)


_ZERO3 = (0.0, 0.0, 0.0)


_sqrt = math.sqrt


_hypot = math.hypot


_isfinite = math.isfinite


_NINF = -math.inf


def _stick_stick(vh: tuple[float, float, float],
                 ctx: _Ctx) -> tuple[list[float], list[float] | None] | None:
    """Both contacts sticking: ``v_o = 0``; the admissible forces, as the reference computes them.

    The forces ``lam = (lam_n0, lam_n1, lam_t0, lam_t1)`` (scaled) with ``G lam = -Bh vh``,
    ``G = [n'_0 n'_1 v_f_0 v_f_1]``, form the line ``lam0 + y Ld``: ``lam0`` is the minimum-norm
    point in the reference's variables ``z = (|n'_0| lam_n0, |n'_1| lam_n1, |v_f_0| lam_t0,
    |v_f_1| lam_t1)`` and ``Ld`` the unit direction in ``z``, as in the reference (up to its sign,
    to which every result below is symmetric). The six cone constraints cut the line as the
    reference's ``_polytope`` / ``_interval`` do.

    Returns
    -------
    (lam, ranges) or None
        ``lam`` (4,); ``ranges`` ``[lo_0, hi_0, ..., lo_3, hi_3]`` when the family is wider than
        the reference's threshold, else ``None``; ``None`` when no admissible force balances.
    """
    tol = ctx.tol
    c0, c1 = ctx.cs
    ax, ay, aq, ex, ey, eq, mu0 = c0  # g0 = n'_0, g2 = v_f_0
    bx, by, bq, fx, fy, fq, mu1 = c1  # g1 = n'_1, g3 = v_f_1
    La, Lb = ctx.ln
    Le, Lf = ctx.lf
    # Null vector of G: d_j = (-1)^j det(G without column j), from two cross products.
    ux, uy, uq = ey * fq - eq * fy, eq * fx - ex * fq, ex * fy - ey * fx  # g2 x g3
    px, py, pq = ay * bq - aq * by, aq * bx - ax * bq, ax * by - ay * bx  # g0 x g1
    d0 = bx * ux + by * uy + bq * uq
    d1 = -(ax * ux + ay * uy + aq * uq)
    d2 = fx * px + fy * py + fq * pq
    d3 = -(ex * px + ey * py + eq * pq)
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = ctx.Bl
    ib = -ctx.s / ctx.fs  # -1 / beta
    vhx, vhy, vhq = vh
    hx = (b00 * vhx + b01 * vhy + b02 * vhq) * ib
    hy = (b10 * vhx + b11 * vhy + b12 * vhq) * ib
    hq = (b20 * vhx + b21 * vhy + b22 * vhq) * ib
    # A particular solution with lam_j = 0 for the best-conditioned j (largest normalized |d_j|),
    # by Cramer on the other three columns (u = g2 x g3 and p = g0 x g1 serve two of the cases).
    r0 = (d0 if d0 >= 0.0 else -d0) * La
    r1 = (d1 if d1 >= 0.0 else -d1) * Lb
    r2 = (d2 if d2 >= 0.0 else -d2) * Le
    r3 = (d3 if d3 >= 0.0 else -d3) * Lf  # |d_j| / prod(other norms), times prod(all norms)
    l0 = l1 = l2 = l3 = 0.0
    if r0 >= r1 and r0 >= r2 and r0 >= r3:  # columns g1, g2, g3: det = d0
        # x1 = h.(g2 x g3) / d0; x2 = h.(g3 x g1) / d0; x3 = h.(g1 x g2) / d0
        l1 = (hx * ux + hy * uy + hq * uq) / d0
        l2 = (hx * (fy * bq - fq * by) + hy * (fq * bx - fx * bq) + hq * (fx * by - fy * bx)) / d0
        l3 = (hx * (by * eq - bq * ey) + hy * (bq * ex - bx * eq) + hq * (bx * ey - by * ex)) / d0
    elif r1 >= r2 and r1 >= r3:  # columns g0, g2, g3: det[g0 g2 g3] = -d1
        l0 = -(hx * ux + hy * uy + hq * uq) / d1
        l2 = -(hx * (fy * aq - fq * ay) + hy * (fq * ax - fx * aq) + hq * (fx * ay - fy * ax)) / d1
        l3 = -(hx * (ay * eq - aq * ey) + hy * (aq * ex - ax * eq) + hq * (ax * ey - ay * ex)) / d1
    elif r2 >= r3:  # columns g0, g1, g3: det[g0 g1 g3] = d2
        l0 = (hx * (by * fq - bq * fy) + hy * (bq * fx - bx * fq) + hq * (bx * fy - by * fx)) / d2
        l1 = (hx * (fy * aq - fq * ay) + hy * (fq * ax - fx * aq) + hq * (fx * ay - fy * ax)) / d2
        l3 = (hx * px + hy * py + hq * pq) / d2
    else:  # columns g0, g1, g2: det[g0 g1 g2] = -d3
        l0 = -(hx * (by * eq - bq * ey) + hy * (bq * ex - bx * eq) + hq * (bx * ey - by * ex)) / d3
        l1 = -(hx * (ey * aq - eq * ay) + hy * (eq * ax - ex * aq) + hq * (ex * ay - ey * ax)) / d3
        l2 = -(hx * px + hy * py + hq * pq) / d3
    # Minimum-norm point and unit direction in z = L lam.
    La2, Lb2, Le2, Lf2 = La * La, Lb * Lb, Le * Le, Lf * Lf
    nd2 = d0 * d0 * La2 + d1 * d1 * Lb2 + d2 * d2 * Le2 + d3 * d3 * Lf2
    t = -(l0 * d0 * La2 + l1 * d1 * Lb2 + l2 * d2 * Le2 + l3 * d3 * Lf2) / nd2
    l0 += t * d0
    l1 += t * d1
    l2 += t * d2
    l3 += t * d3
    nd = _sqrt(nd2)
    e0, e1, e2, e3 = d0 / nd, d1 / nd, d2 / nd, d3 / nd
    # The reference's _family_forces -> _polytope (d = 1) -> _interval, with doubt bands.
    sf = 1.0
    for x in (l0, l1, l2, l3):
        if x > sf:
            sf = x
        elif -x > sf:
            sf = -x
    u = mu0 * l0
    w = mu1 * l1
    cs6 = (l0, u - l2, u + l2, l1, w - l3, w + l3)
    u = mu0 * e0
    w = mu1 * e1
    as6 = (e0, u - e2, u + e2, e1, w - e3, w + e3)
    tiny = 1.0
    for x in as6:
        if x > tiny:
            tiny = x
        elif -x > tiny:
            tiny = -x
    tiny *= 1e-13
    slack = tol * sf
    lo = _NINF
    hi = amin = _INF
    for i in range(6):
        ci = cs6[i]
        ai = as6[i]
        m = ai if ai >= 0.0 else -ai
        if m <= tiny:
            if m > 1e-2 * tiny:
                raise _Fallback("sticking pair: a constraint nearly parallel to the force family")
            if -1.5 * slack < ci < -0.5 * slack:
                raise _Fallback("sticking pair: a constant constraint near its slack")
            if ci < -slack:
                return None  # a constant constraint violated beyond the slack: empty in both passes
            continue
        if m < 1e2 * tiny:
            raise _Fallback("sticking pair: a constraint nearly parallel to the force family")
        if m < amin:
            amin = m
        b = -ci / ai
        if ai > 0.0:
            if b > lo:
                lo = b
        elif b < hi:
            hi = b
    # |c_i| <= (1 + mu) sf: the interval ends are known to about 1e-10 (2 + mu) sf / min|a_i|.
    delta = 1e-10 * (2.0 + (mu0 if mu0 > mu1 else mu1)) * sf / amin if amin < _INF else 0.0
    d = hi - lo
    if -delta <= d <= delta:
        raise _Fallback("sticking pair: force family collapses to a point")
    if d < 0.0:  # empty: the reference's second pass, each constraint relaxed by its slack
        lo, hi = _NINF, _INF
        for i in range(6):
            ai = as6[i]
            if -tiny <= ai <= tiny:
                continue
            b = (-slack - cs6[i]) / ai
            if ai > 0.0:
                if b > lo:
                    lo = b
            elif b < hi:
                hi = b
        d = hi - lo
        if -delta <= d <= delta:
            raise _Fallback("sticking pair: force family collapses to a point")
        if d < 0.0:
            return None
    fl, fh = lo > _NINF, hi < _INF
    y = 0.5 * (lo + hi) if fl and fh else lo if fl else hi if fh else 0.0
    etiny = 1.0
    for x in (e0, e1, e2, e3):
        if x > etiny:
            etiny = x
        elif -x > etiny:
            etiny = -x
    etiny *= 1e-13
    rng: list[float] = []
    width = 0.0
    for b, e in ((l0, e0), (l1, e1), (l2, e2), (l3, e3)):
        m = e if e >= 0.0 else -e
        if 1e-2 * etiny < m < 1e2 * etiny:
            raise _Fallback("sticking pair: a force nearly constant on its family")
        if m <= etiny:
            rng += (b, b)
            continue
        p, q = b + e * lo, b + e * hi
        if p > q:
            p, q = q, p
        rng += (p, q)
        if q - p > width:
            width = q - p
    lam = [l0 + e0 * y, l1 + e1 * y, l2 + e2 * y, l3 + e3 * y]
    thr = GROUP_FACTOR * tol * sf
    if 0.5 * thr < width < 2.0 * thr:
        raise _Fallback("sticking pair: force family width near the threshold")
    return lam, (rng if width > thr else None)
