r"""Fast path of the forward model for one or two contacts, in plain Python floats.

:class:`synth.forward.ForwardModel` prepares, for every new contact state, the ``4**K`` mode
systems with some 150 small numpy calls (300-800 us), which dominates a simulation where the
configuration changes at every step. For ``K <= 2`` this module solves the same enumeration
directly for one command, with scalar arithmetic on 3-vectors and explicit 1x1 / 2x2 / 3x3
elimination, and builds the same :class:`~synth.forward.Prediction` (the same classes, fields and
array shapes). :func:`synth.forward.predict` uses it by default for ``K <= 2``.

It decides only the cases it can decide *as the reference would*, and hands every other case
back (:func:`predict_fast` returns ``None``; :func:`fallback_reason` says why), so that
:func:`~synth.forward.predict` then runs the reference. The result is the same status and the
same solutions (modes, ``v_o``, ``lam_n``, ``lam_t``, ``reaction``, force ranges), to rounding.

Method
------
Everything is scaled as in the reference: ``vh = v_c / |v_c|``, ``Bh = B / max(diag B)``,
``Wh = Bh^-1``; forces in units of ``|v_c| max(diag B)``. With the rows
``R = (n'_0, v_f_0, n'_1, v_f_1)`` and their Gram matrix ``Gamma = R Wh R^T``, the equalities
of every mode assignment are a small system in ``Gamma`` with right-hand side ``-R vh`` (the
velocity ``v_o = vh + Wh G lam`` is only formed for accepted assignments):

* separate / separate: no unknowns;
* one contact sliding (column ``n' -+ mu v_f``): 1x1; sticking (``n'``, ``v_f``): 2x2;
* both sliding: 2x2; one sticking and one sliding: 3x3, by the Schur complement of the
  sticking 2x2 block;
* both sticking: four forces, three equations: the velocity is zero and the forces are the line
  ``lam0 + y Ld``, cut by the two friction cones exactly as the reference's ``_interval`` does,
  with the reference's ``lam0`` (the minimum-norm point in its normalized variables) and its
  unit direction ``Ld`` (up to a sign, to which every result is symmetric).

The accepted assignments are then grouped by velocity as the reference groups them, and each
group reports its first *exact* member (the modes implied by its velocity are its own). Accepted
assignments with zero velocity are the ends of the sticking pair's force family and form its
group, whose solution is the family.

Each test value is a linear function of ``vh``; the reference accepts it when it is
``>= -tol max(1, |row|_1)``. From the determinant of each assignment's system (a Hadamard bound
on its normalized inverse) and, when that is not enough, from its explicit inverse, the fast
path bounds ``|row|_1`` (``U``) and the reference's regularity measure
``|inv(M_normalized)|_inf |Wh|_1``.

Degeneracy and doubt: when the fast path falls back
---------------------------------------------------
Every decision of the reference is repeated with a margin; a value inside the margin is "in
doubt" and the case goes to the reference:

* a test passes when its value is ``>= -tol / 2`` and fails when ``< -c tol U``, with
  ``c = 3 max(|n'|, |v_f|) (1 + mu)`` (conservative enough that no end of the sticking pair's
  force family is ever rejected, which makes "no zero-velocity candidate" prove that the pair
  has no admissible forces, so the family is only computed when it matters); between, doubt;
* a system whose bound ``U`` or regularity measure exceeds ``1e-4 / tol`` (or is exactly
  singular): the reference may treat it as singular (pseudo-inverse, null space, velocity
  family when ``n'^T B^-1 e = 0``), or rounding may decide its tests;
* both sticking with the four vectors ``n'_k, v_f_k`` not decisively spanning R^3 (the
  reference's SVD rank test against ``tol |Wh|_1``, bounded by the largest normalized 3x3
  minor): a velocity family or a two-dimensional force family;
* an exactness decision (a separating or sliding speed within ``[tv/2, 2 tv]``), a grouping
  decision (a velocity difference within a factor 2 of the grouping distance, a velocity
  near but not at zero), a group without an exact member;
* labels (``lam_n`` against ``tf``, slip against ``tv``), the family's width, its tiny
  coefficients, constant constraints and interval ends (the family collapsing to a point, as for
  a face contact pushed exactly along its friction cone's edge) within a factor of their
  thresholds;
* a zero command, more than two contacts, invalid input (the reference raises the error), a
  damping matrix that is not exactly symmetric, non-finite contact data;
* a command whose ``|v_c|^2`` overflows or leaves the normal floats (the reference scales it by
  a power of two), a velocity or force that overflows (the reference raises the error).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from synth.forward import GROUP_FACTOR, Prediction, Solution
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState

__all__ = ["fallback_reason", "predict_fast"]

_SQ3 = math.sqrt(3.0)
#: ``False``: the closed forms never decide by their determinant bounds, every assignment goes to
#: the generic :func:`_exact` (for tests of that path).
_CHEAP = True
_ZERO3 = (0.0, 0.0, 0.0)
_INF = math.inf

# A candidate: (mode index 4 code0 + code1, scaled V, scaled lam_n, scaled lam_t, codes, margin; see _finish).
_Cand = tuple[int, tuple[float, float, float], list[float], list[float], tuple[int, ...], float | None]


class _Fallback(Exception):
    """The fast path cannot decide this case exactly as the reference would."""


def predict_fast(state: ContactState, v_c: Any, *, tol: float = 1e-9) -> Prediction | None:
    """The prediction of :func:`synth.forward.predict` for ``K <= 2`` contacts, or ``None``.

    Parameters
    ----------
    state : ContactState
        The contacts and the damping ``B``.
    v_c : array_like (3,)
        Commanded velocity ``(v_x, v_y, v_q)`` [length/s].
    tol : float
        Relative tolerance, as for :func:`~synth.forward.predict`.

    Returns
    -------
    Prediction or None
        ``None`` when the case must be decided by the reference (degenerate or borderline
        systems, invalid input, more than two contacts); see the module docstring.
    """
    try:
        return _predict(state, v_c, tol)
    except (_Fallback, ZeroDivisionError):
        return None


def fallback_reason(state: ContactState, v_c: Any, *, tol: float = 1e-9) -> str | None:
    """Why :func:`predict_fast` hands this case to the reference, or ``None`` when it does not."""
    try:
        _predict(state, v_c, tol)
    except _Fallback as exc:
        return str(exc)
    except ZeroDivisionError:
        return "a singular mode system"
    return None


# --------------------------------------------------------------------------------------------
# Input
# --------------------------------------------------------------------------------------------


def _command(v_c: Any) -> tuple[float, float, float]:
    if type(v_c) is np.ndarray:
        if v_c.shape != (3,) or v_c.dtype.kind not in "fi":
            raise _Fallback("command is not a float array of shape (3,)")
        vx, vy, vq = v_c.tolist()
    elif type(v_c) in (list, tuple) and len(v_c) == 3:
        vx, vy, vq = v_c
        if not (type(vx) in (float, int) and type(vy) in (float, int) and type(vq) in (float, int)):
            raise _Fallback("command is not three Python numbers")
    else:
        raise _Fallback("command is neither a float array nor three numbers")
    vx, vy, vq = float(vx), float(vy), float(vq)
    if not math.isfinite(vx + vy + vq):
        raise _Fallback("command is not finite")
    return vx, vy, vq


def _damping(state: ContactState) -> list[list[float]]:
    B = state.damping
    if type(B) is not np.ndarray or B.shape != (3, 3) or B.dtype.kind not in "fi":
        B = np.asarray(B, dtype=float)
        if B.shape != (3, 3):
            raise _Fallback("damping is not 3x3")
    Bl: list[list[float]] = B.tolist()
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = Bl
    if not math.isfinite(b00 + b01 + b02 + b10 + b11 + b12 + b20 + b21 + b22):
        raise _Fallback("damping is not finite")
    if b01 != b10 or b02 != b20 or b12 != b21:
        raise _Fallback("damping is not exactly symmetric")
    m2 = b00 * b11 - b01 * b10
    m3 = (b00 * (b11 * b22 - b12 * b21) - b01 * (b10 * b22 - b12 * b20) + b02 * (b10 * b21 - b11 * b20))
    if not (b00 > 0 and m2 > 0 and m3 > 0):
        raise _Fallback("damping is not positive definite")
    return Bl


def _contacts(state: ContactState) -> list[tuple[float, float, float, float, float, float, float]]:
    """Per contact ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)``: the floats of ``state.N``, ``state.F``."""
    cs = state.contacts
    out = []
    if type(state) is ContactState and all(type(g) is ContactGeometry for g in cs):
        for g in cs:
            n, r, rho = g.n, g.r, g.rho
            if type(n) is np.ndarray and type(r) is np.ndarray and n.shape == (2,) and r.shape == (2,):
                nx, ny = n.tolist()
                rx, ry = r.tolist()
            else:
                nx, ny, rx, ry = float(n[0]), float(n[1]), float(r[0]), float(r[1])
            out.append((nx, ny, (nx * ry - ny * rx) / rho, ny, -nx, (nx * rx + ny * ry) / rho, float(g.mu)))
    else:  # anything else: through the generic properties
        K = len(cs)
        N = np.asarray(state.N, dtype=float).reshape(3, K).T.tolist()
        F = np.asarray(state.F, dtype=float).reshape(3, K).T.tolist()
        mu = np.asarray(state.mu, dtype=float).reshape(K).tolist()
        out = [(*N[k], *F[k], mu[k]) for k in range(K)]
    for c in out:
        if not math.isfinite(c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + c[6]) or not c[6] >= 0.0:
            raise _Fallback("contact data not finite or mu < 0")
    return out


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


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

    __slots__ = ("Bl", "crej", "cs", "fs", "lf", "lim", "ln", "s", "tol", "v", "wnorm")

    def __init__(self, Bl: list[list[float]], cs: list[tuple[float, float, float, float, float, float, float]],
                 ln: list[float], lf: list[float], s: float, fs: float, tol: float, v: tuple[float, float, float],
                 wnorm: float, crej: float) -> None:
        self.Bl, self.cs, self.ln, self.lf, self.s, self.fs, self.tol, self.v = Bl, cs, ln, lf, s, fs, tol, v
        self.wnorm, self.crej, self.lim = wnorm, crej, 1e-4 / tol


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


# --------------------------------------------------------------------------------------------
# The enumeration
# --------------------------------------------------------------------------------------------

#: ``(B rows, beta, Wh, |Wh|_1)`` of the last damping matrix seen (validated): B is usually the
#: problem's, the same from call to call.
_last_damping: list[Any] = [None]
_sqrt = math.sqrt
_hypot = math.hypot
_isfinite = math.isfinite
_NINF = -math.inf
_F64 = np.dtype(np.float64)
_UNIT = 1.0 - 1e-9
_TINY2 = 2.0**-1000


def _predict(state: ContactState, v_c: Any, tol: Any) -> Prediction:
    if type(tol) is not float or not 0.0 < tol < 1.0:
        if isinstance(tol, bool) or not isinstance(tol, int | float) or not 0 < tol < 1:
            raise _Fallback("invalid tol")
        tol = float(tol)
    gs = state.contacts
    K = len(gs)
    if K > 2:
        raise _Fallback("more than two contacts")
    B = state.damping
    Bl = B.tolist() if type(B) is np.ndarray and B.dtype is _F64 and B.shape == (3, 3) else _damping(state)
    last = _last_damping[0]  # one tuple, read once: safe if several threads call
    if last is not None and Bl == last[0]:
        _, beta, Wh, wnorm = last
    else:
        Bl = _damping(state)
        (b00, b01, b02), (_, b11, b12), (_, _, b22) = Bl
        beta = max(b00, b11, b22)
        # Wh = inverse of Bh = B / beta (symmetric), by cofactors.
        h00, h01, h02, h11, h12, h22 = b00 / beta, b01 / beta, b02 / beta, b11 / beta, b12 / beta, b22 / beta
        c00 = h11 * h22 - h12 * h12
        c01 = h02 * h12 - h01 * h22
        c02 = h01 * h12 - h02 * h11
        det = h00 * c00 + h01 * c01 + h02 * c02
        w00, w01, w02 = c00 / det, c01 / det, c02 / det
        w11 = (h00 * h22 - h02 * h02) / det
        w12 = (h01 * h02 - h00 * h12) / det
        w22 = (h00 * h11 - h01 * h01) / det
        Wh = (w00, w01, w02, w11, w12, w22)
        wnorm = max(abs(w00) + abs(w01) + abs(w02), abs(w01) + abs(w11) + abs(w12),
                    abs(w02) + abs(w12) + abs(w22))
        _last_damping[0] = (Bl, beta, Wh, wnorm)
    # The command.
    if type(v_c) is np.ndarray and v_c.dtype is _F64 and v_c.ndim == 1:
        try:
            vx, vy, vq = v_c.tolist()
        except ValueError:
            raise _Fallback("command does not have shape (3,)") from None
    else:
        vx, vy, vq = _command(v_c)
    s = vx * vx + vy * vy + vq * vq
    if s - s != 0.0:
        raise _Fallback("command is not finite, or |v_c|^2 overflows")
    # The contacts: (n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu), the same floats as state.N, state.F;
    # with |n'|, |v_f|, and the constants of the rejection thresholds.
    cs: list[tuple[float, float, float, float, float, float, float]] = []
    ln_: list[float] = []
    lf_: list[float] = []
    lmax = mumax = 0.0
    exact_types = type(state) is ContactState
    for g in gs:
        if exact_types and type(g) is ContactGeometry:
            try:
                nx, ny = g.n.tolist()
                rx, ry = g.r.tolist()
            except (AttributeError, TypeError, ValueError):
                n, r = g.n, g.r
                nx, ny, rx, ry = float(n[0]), float(n[1]), float(r[0]), float(r[1])
            rho, mu = g.rho, g.mu
            if type(mu) is not float:
                mu = float(mu)
            c = (nx, ny, (nx * ry - ny * rx) / rho, ny, -nx, (nx * rx + ny * ry) / rho, mu)
        else:
            c = _contacts(state)[len(cs)]
        nx, ny, nq, _, _, fq, mu = c
        t = nx + ny + nq + fq + mu
        if t - t != 0.0 or not mu >= 0.0:
            raise _Fallback("contact data not finite or mu < 0")
        u = nx * nx + ny * ny
        Ln, Lf = _sqrt(u + nq * nq), _sqrt(u + fq * fq)
        if Ln < _UNIT or Lf < _UNIT:  # the bounds use |n'|, |v_f|, |n' -+ mu v_f| >= 1
            raise _Fallback("contact normal not a unit vector")
        cs.append(c)
        ln_.append(Ln)
        lf_.append(Lf)
        if Ln > lmax:
            lmax = Ln
        if Lf > lmax:
            lmax = Lf
        if mu > mumax:
            mumax = mu
    if K == 0:
        z = np.zeros(0)
        free = Solution(np.array([vx, vy, vq]), (), z, z.copy(), np.zeros(3), normal_speed=z.copy(),
                        sliding_speed=z.copy())
        return Prediction("unique", (free,))
    if s == 0.0:
        raise _Fallback("zero command")
    if s < _TINY2:
        raise _Fallback("|v_c|^2 below the normal floats (the reference scales such a command)")
    s = _sqrt(s)
    if wnorm > 1e-4 / tol:
        raise _Fallback("damping ill-conditioned")
    # Rejections are conservative enough that no end of the sticking pair's force family is
    # rejected (see _finish): its tests are >= -2 tol sf, sf <= 2 max(|n'|, |v_f|) (1 + mu) max|lam|.
    ctx = _Ctx(Bl, cs, ln_, lf_, s, s * beta, tol, (vx, vy, vq), wnorm, 3.0 * lmax * (1.0 + mumax))
    vh = (vx / s, vy / s, vq / s)
    if K == 1:
        return _one(Wh, vh, ctx)
    return _two(Wh, vh, ctx)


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
