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

import math
from typing import Any

import numpy as np

from synth.forward.fast_results import _Ctx, _Fallback, _sqrt
from synth.forward.fast_systems import _UNIT, _one, _two
from synth.forward.results import Prediction, Solution
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState

__all__ = ["fallback_reason", "predict_fast", "predict_floats", "predict_status_floats"]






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
        try:
            B = np.asarray(B, dtype=float)
        except (TypeError, ValueError):
            raise _Fallback("damping is not an array of numbers") from None
        if B.shape != (3, 3):
            raise _Fallback("damping is not 3x3")
    return _damping_rows(B.tolist())


def _damping_rows(Bl: Any) -> list[list[float]]:
    """``Bl`` (three rows of three floats) validated: finite, exactly symmetric, positive definite."""
    if not (type(Bl) is list and len(Bl) == 3 and all(type(r) is list and len(r) == 3 for r in Bl)
            and all(type(x) is float for r in Bl for x in r)):
        try:
            Bl = [[float(x) for x in r] for r in Bl]
        except (TypeError, ValueError):
            raise _Fallback("damping is not three rows of three numbers") from None
        if len(Bl) != 3 or any(len(r) != 3 for r in Bl):
            raise _Fallback("damping is not 3x3")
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
    """Per contact ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)``: the floats of ``state.N``, ``state.F``, read through
    the generic properties (the path of states or contacts that are not exactly ``ContactState`` /
    ``ContactGeometry``; :func:`_predict` reads those directly)."""
    K = len(state.contacts)
    try:
        N = np.asarray(state.N, dtype=float).reshape(3, K).T.tolist()
        F = np.asarray(state.F, dtype=float).reshape(3, K).T.tolist()
        mu = np.asarray(state.mu, dtype=float).reshape(K).tolist()
    except (TypeError, ValueError):
        raise _Fallback("contact data are not numbers") from None
    out = [(*N[k], *F[k], mu[k]) for k in range(K)]
    for c in out:
        if not math.isfinite(c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + c[6]) or not c[6] >= 0.0:
            raise _Fallback("contact data not finite or mu < 0")
    return out


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


















# --------------------------------------------------------------------------------------------
# The enumeration
# --------------------------------------------------------------------------------------------

#: ``(B rows, beta, Wh, |Wh|_1)`` of the last damping matrix seen (validated): B is usually the
#: problem's, the same from call to call.
_last_damping: list[Any] = [None]
_F64 = np.dtype(np.float64)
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
    # The contacts: (n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu), the same floats as state.N, state.F.
    cs: list[tuple[float, float, float, float, float, float, float]] = []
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
                try:
                    mu = float(mu)
                except (TypeError, ValueError):
                    raise _Fallback("mu is not a number") from None
            cs.append((nx, ny, (nx * ry - ny * rx) / rho, ny, -nx, (nx * rx + ny * ry) / rho, mu))
        else:
            cs.append(_contacts(state)[len(cs)])
    return _predict_rows(Bl, cs, v_c, tol)


def predict_floats(B: list[list[float]], cs: list[tuple[float, float, float, float, float, float, float]], v_c: Any, *,
                   tol: float = 1e-9) -> Prediction | None:
    """:func:`predict_fast` from plain floats: the damping ``B`` as three rows, per contact
    ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)`` with ``v_f_x = n'_y``, ``v_f_y = -n'_x`` (the floats
    :func:`predict_fast` reads from a :class:`ContactState`; at most two contacts) and the command ``v_c``
    [length/s]. The same prediction as :func:`predict_fast` on a state with these floats, or ``None`` where that
    hands the case to the reference."""
    if len(cs) > 2 or any(c[3] != c[1] or c[4] != -c[0] for c in cs):
        return None
    try:
        return _predict_rows(B, cs, v_c, tol)
    except (_Fallback, ZeroDivisionError):
        return None


def predict_status_floats(B: list[list[float]], cs: list[tuple[float, float, float, float, float, float, float]],
                          v_c: Any, *, tol: float = 1e-9) -> str | None:
    """The ``status`` of :func:`predict_floats` (``"unique"``, ``"ambiguous"`` or ``"none"``), deciding everything
    that decides it (every assignment, grouping, label and overflow test, with the same hand-backs) but building no
    solution arrays; ``None`` where :func:`predict_fast` hands the case to the reference."""
    if len(cs) > 2:
        return None
    for c in cs:
        if c[3] != c[1] or c[4] != -c[0]:
            return None
    try:
        return _predict_rows(B, cs, v_c, tol, True).status
    except (_Fallback, ZeroDivisionError):
        return None


def _predict_rows(Bl: list[list[float]], cs: list[tuple[float, float, float, float, float, float, float]], v_c: Any,
                  tol: float, status_only: bool = False) -> Prediction:
    """The enumeration from the damping rows ``Bl`` and the contacts' rows ``cs`` (validated here); with
    ``status_only`` its solutions are None (see :class:`synth.forward.fast_results._Ctx`)."""
    K = len(cs)
    last = _last_damping[0]  # one tuple, read once: safe if several threads call
    if last is not None and Bl == last[0]:
        # equal in value to the validated float rows (rows of Decimals or float32 too): compute with those
        Bl, beta, Wh, wnorm = last
    else:
        Bl = _damping_rows(Bl)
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
    # |n'|, |v_f|, and the constants of the rejection thresholds.
    ln_: list[float] = []
    lf_: list[float] = []
    lmax = mumax = 0.0
    for c in cs:
        nx, ny, nq, _, _, fq, mu = c
        t = nx + ny + nq + fq + mu
        if t - t != 0.0 or not mu >= 0.0:
            raise _Fallback("contact data not finite or mu < 0")
        u = nx * nx + ny * ny
        Ln, Lf = _sqrt(u + nq * nq), _sqrt(u + fq * fq)
        if Ln < _UNIT or Lf < _UNIT:  # the bounds use |n'|, |v_f|, |n' -+ mu v_f| >= 1
            raise _Fallback("contact normal not a unit vector")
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
    ctx = _Ctx(Bl, cs, ln_, lf_, s, s * beta, tol, (vx, vy, vq), wnorm, 3.0 * lmax * (1.0 + mumax), status_only)
    vh = (vx / s, vy / s, vq / s)
    if K == 1:
        return _one(Wh, vh, ctx)
    return _two(Wh, vh, ctx)
















