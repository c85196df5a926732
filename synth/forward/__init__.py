r"""The exact forward model ("the referee"): every quasi-static motion of a damping-controlled object.

Given the contact state at one configuration (active basic contacts ``k = 0..K-1`` with the
generalized normal ``n'_k`` and friction vector ``v_f_k``, friction coefficients ``mu_k``, and
the damping matrix ``B``, symmetric positive definite, all in generalized coordinates
``(x, y, q = rho phi)``) and a commanded velocity ``v_c``, :func:`predict` finds **every**
``(v_o, lam_n, lam_t)`` with the quasi-static balance (eq. 5, ``conventions.md``)

.. math::

    B (v_c - v_o) + \sum_k (\lambda_{n,k} n'_k + \lambda_{t,k} v_{f,k}) = 0

and, at every contact, exactly one of (exact Coulomb friction, velocity-level contact):

==========  ======================================================================
separate    ``lam_n = lam_t = 0``, ``n'.v_o >= 0``
stick       ``n'.v_o = 0``, ``v_f.v_o = 0``, ``lam_n >= 0``, ``|lam_t| <= mu lam_n``
slide+      ``n'.v_o = 0``, ``v_f.v_o > 0``, ``lam_t = -mu lam_n``, ``lam_n >= 0``
slide-      ``n'.v_o = 0``, ``v_f.v_o < 0``, ``lam_t = +mu lam_n``, ``lam_n >= 0``
==========  ======================================================================

``lam_n`` is the normal contact force [force], ``lam_t`` the tangential one along
``t = (n_y, -n_x)`` [force]; ``lam_n n' + lam_t v_f`` is their generalized force
``(F_x, F_y, tau / rho)``. ``n'.v_o`` is the normal speed and ``v_f.v_o`` the sliding speed of the
mobile object's material point at the contact [length/s].

Method
------
All ``4**K`` mode assignments are enumerated. In each, the equalities are linear; eliminating
``v_o = v_c + B^-1 G lam`` leaves a square system ``M z = -A v_c`` in the free force variables
``z`` (``A`` stacks the velocity constraints ``n'_k`` / ``v_f_k``, ``G P`` the force columns), which
is inverted once per contact state (:class:`ForwardModel`), so that a prediction is one small
matrix product and vectorized sign checks. Singular systems are handled exactly:

* *forces statically indeterminate* (``v_o`` unique, e.g. two sticking contacts): the velocity
  is checked, and the set of contact forces compatible with Coulomb's law at that velocity is
  computed (an interval, or a small polytope ranged exactly by vertex enumeration,
  :mod:`synth.forward.polytope`); a representative and the force ranges are returned and the solution
  is marked ``indeterminate``;
* *velocity not unique* (e.g. ``n'^T B^-1 e = 0`` for a sliding contact): the solution family is
  a polytope; its velocity and force ranges are returned (``v_o_range``).

Solutions are then grouped by velocity (a solution on the boundary between modes is found by
several assignments; it is reported once), and every contact's label is derived from the values:
``lam_n ~ 0`` -> ``separate``; otherwise ``v_f.v_o ~ 0`` -> ``stick``; otherwise ``slide+`` /
``slide-`` by the sign of the sliding speed. Comparisons are made on the problem scaled to
``|v_c| = 1`` and ``max(diag B) = 1`` with the relative tolerance ``tol``.
"""

from __future__ import annotations

import itertools
import math
import os
import weakref
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError
from synth.forward.polytope import polyhedron_ranges
from synth.geometry.state import ContactState

#: Contact-mode labels, indexed by the mode codes used internally.
MODES: tuple[str, ...] = ("separate", "stick", "slide+", "slide-")
SEP, STICK, SLIDE_POS, SLIDE_NEG = 0, 1, 2, 3

#: Largest number of simultaneous contacts :func:`predict` accepts (4**K mode assignments).
MAX_CONTACTS = 4

#: Solutions whose velocities differ by less than ``GROUP_FACTOR * tol`` (scaled) are one solution.
GROUP_FACTOR = 100.0


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


def _floats(a: Array | None) -> Any:
    """JSON-ready nested list; infinite range ends become ``None``."""
    if a is None:
        return None
    return [_floats(x) if np.ndim(x) else (float(x) if math.isfinite(float(x)) else None) for x in a]


@dataclass(frozen=True)
class Solution:
    """One quasi-static motion and its contact forces.

    Attributes
    ----------
    v_o : array (3,)
        Velocity of the object ``(v_x, v_y, v_q = rho omega)`` [length/s]. For a velocity family
        (``v_o_range`` not ``None``) a representative member.
    modes : tuple of str
        Per contact, in file order: ``"separate"``, ``"stick"``, ``"slide+"`` or ``"slide-"``,
        derived from the values (``lam_n ~ 0`` -> separate; ``v_f.v_o ~ 0`` -> stick; else the sign
        of ``v_f.v_o``).
    lam_n, lam_t : array (K,)
        Normal and tangential contact forces [force] (tangential along ``t = (n_y, -n_x)``).
        When ``indeterminate``, a representative of the solution family.
    reaction : array (3,)
        ``sum_k lam_n_k n'_k + lam_t_k v_f_k = B (v_o - v_c)``, the generalized contact force
        ``(F_x, F_y, tau / rho)`` [force].
    indeterminate : bool
        The forces (or the velocity) are not unique: ``lam_n``, ``lam_t`` (and ``v_o``) are a
        representative member of a convex family, whose ranges are given below.
    lam_n_range, lam_t_range : array (K, 2) or None
        ``[min, max]`` of each force over the family (``inf`` for an unbounded end, e.g. the
        internal squeeze force of a jammed peg); ``None`` when the forces are unique.
    v_o_range : array (3, 2) or None
        ``[min, max]`` of each velocity component over the family; ``None`` when ``v_o`` is unique
        (always, except in degenerate cases such as ``n'^T B^-1 e = 0``).
    normal_speed : array (K,)
        ``n'_k . v_o`` [length/s]: zero in contact, positive when separating.
    sliding_speed : array (K,)
        ``v_f_k . v_o`` [length/s]: sliding speed of the material point along ``t``.
    residual : float
        ``|B (v_c - v_o) + reaction|`` [force] (rounding level).
    """

    v_o: Array
    modes: tuple[str, ...]
    lam_n: Array
    lam_t: Array
    reaction: Array
    indeterminate: bool = False
    lam_n_range: Array | None = None
    lam_t_range: Array | None = None
    v_o_range: Array | None = None
    normal_speed: Array = field(default_factory=lambda: np.zeros(0))
    sliding_speed: Array = field(default_factory=lambda: np.zeros(0))
    residual: float = 0.0

    @property
    def velocity_unique(self) -> bool:
        """Whether ``v_o`` is a single velocity (not a velocity family)."""
        return self.v_o_range is None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``v_o``, ``modes``, ``lam_n``, ``lam_t``, ``reaction``, ``indeterminate``,
        and, for families, ``lam_n_range``, ``lam_t_range``, ``v_o_range`` (``None`` for an
        unbounded end).
        """
        d: dict[str, Any] = {
            "v_o": _floats(self.v_o),
            "modes": list(self.modes),
            "lam_n": _floats(self.lam_n),
            "lam_t": _floats(self.lam_t),
            "reaction": _floats(self.reaction),
            "indeterminate": bool(self.indeterminate),
        }
        if self.indeterminate:
            d["lam_n_range"] = _floats(self.lam_n_range)
            d["lam_t_range"] = _floats(self.lam_t_range)
            d["v_o_range"] = _floats(self.v_o_range)
        return d


@dataclass(frozen=True)
class Prediction:
    """Every motion the forward model admits for one command.

    Attributes
    ----------
    status : str
        ``"unique"`` (one solution with a unique velocity), ``"ambiguous"`` (several solutions,
        or a continuum of velocities) or ``"none"`` (no quasi-static solution).
    solutions : tuple of Solution
        Distinct solutions (distinct velocities); point solutions first, in mode-enumeration
        order, then velocity families.
    """

    status: str
    solutions: tuple[Solution, ...]

    def unique(self) -> Solution:
        """The single solution.

        Raises
        ------
        IllPosedError
            When the prediction is ``"ambiguous"`` or ``"none"``; the message lists the candidates.
        """
        from synth.errors import IllPosedError

        if self.status == "unique":
            return self.solutions[0]
        if self.status == "none":
            raise IllPosedError("the forward model has no quasi-static solution for this command")
        desc = "; ".join(f"v_o = {np.array2string(s.v_o, precision=4)} ({', '.join(s.modes)})"
                         + (" [velocity family]" if s.v_o_range is not None else "") for s in self.solutions)
        raise IllPosedError(f"the forward model's outcome is ambiguous: {len(self.solutions)} solutions: {desc}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``{"status", "solutions": [Solution.to_dict(), ...]}``."""
        return {"status": self.status, "solutions": [s.to_dict() for s in self.solutions]}


# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------


def _as_velocity(v_c: Any) -> Array:
    try:
        v = np.asarray(v_c, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"the commanded velocity must be three numbers (v_x, v_y, v_q), got {v_c!r}") from exc
    if v.shape != (3,):
        raise InputError(f"the commanded velocity must have shape (3,) = (v_x, v_y, v_q), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"the commanded velocity must be finite, got {v.tolist()}")
    return v


def _check_tol(tol: Any) -> float:
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not math.isfinite(tol) or not 0 < tol < 1:
        raise InputError(f"tol must be a number in (0, 1), got {tol!r}")
    return float(tol)


@cache
def _tables(K: int) -> tuple[Any, ...]:
    """Index tables of the ``4**K`` mode assignments (depend on ``K`` only).

    Slots: variable / constraint slot ``2k`` is contact ``k``'s normal (``n'_k`` row, ``lam_n``),
    slot ``2k + 1`` its tangential one (``v_f_k`` row, ``lam_t``, sticking only). Columns of the
    universal force matrix: ``4k + (0: n', 1: v_f, 2: n' - mu v_f, 3: n' + mu v_f)``.
    """
    codes = np.array(list(itertools.product(range(4), repeat=K)), dtype=np.int64).reshape(4**K, K)
    nm, D = codes.shape[0], 2 * K
    used = np.zeros((nm, D), dtype=bool)
    used[:, 0::2] = codes != SEP
    used[:, 1::2] = codes == STICK
    colidx = np.zeros((nm, D), dtype=np.int64)
    base = 4 * np.arange(K)
    colidx[:, 0::2] = base + np.array([0, 0, 2, 3])[codes]
    colidx[:, 1::2] = base + 1
    size = used.sum(axis=1)
    sgn = np.array([0.0, 0.0, -1.0, 1.0])[codes]  # lam_t = sgn * mu * lam_n when sliding
    pair = used[:, :, None] & used[:, None, :]
    # Which of the 7 test rows of each contact apply (order: gap >= 0, -gap >= 0, slip >= 0,
    # -slip >= 0, lam_n >= 0, mu lam_n - lam_t >= 0, mu lam_n + lam_t >= 0), for a regular
    # assignment, a statically indeterminate one (no force tests: forces come later) and a
    # velocity family (equalities only).
    sep, stick = codes == SEP, codes == STICK
    pos, neg = stick | (codes == SLIDE_POS), stick | (codes == SLIDE_NEG)
    ones = np.ones_like(sep)
    t_reg = np.stack([ones, ~sep, pos, neg, ~sep, stick, stick], axis=2).reshape(-1, 7 * K)
    t_sing = np.stack([ones, ~sep, pos, neg, ~ones, ~ones, ~ones], axis=2).reshape(-1, 7 * K)
    t_fam = np.stack([~sep, ~sep, stick, stick, ~ones, ~ones, ~ones], axis=2).reshape(-1, 7 * K)
    for a in (codes, used, colidx, size, sgn, pair, t_reg, t_sing, t_fam):
        a.setflags(write=False)
    return codes, used, colidx, size, sgn, pair, t_reg, t_sing, t_fam


def _polytope(c0: Array, Cn: Array, obj0: Array, objd: Array,
              slack: Array) -> tuple[Array, Array, Array] | None:
    """Ranges of ``obj0 + objd @ y`` over ``{y : c0 + Cn @ y >= -slack}``.

    Parameters
    ----------
    c0 : array (m,)
        Constant part of the ``m`` constraints.
    Cn : array (m, d)
        Their linear part in the ``d`` free parameters.
    obj0 : array (p,)
        Constant part of the ``p`` affine objectives.
    objd : array (p, d)
        Their linear part.
    slack : array (m,)
        Tolerance of each constraint.

    Returns
    -------
    (lo, hi, y) or None
        ``lo``, ``hi`` shape (p,) (``-inf`` / ``inf`` for unbounded ends) and a representative
        feasible ``y`` (d,); ``None`` when the polytope is empty.

    The ranges are those of the exact polytope (``slack = 0``, up to rounding) when it is not
    empty, else those of the relaxed one. ``d = 1`` is an interval (:func:`_interval`);
    ``d >= 2`` is solved exactly by vertex and extreme-ray enumeration
    (:func:`synth.forward.polytope.polyhedron_ranges`): the maximum of a linear function over a
    polyhedron is attained at a vertex or is infinite along a ray, so no iterative solver is
    involved. The representative is then the centroid of the vertices.
    """
    d = Cn.shape[1]
    if d == 0:
        if np.all(c0 >= -slack):
            return obj0.copy(), obj0.copy(), np.zeros(0)
        return None
    if d == 1:
        iv = _interval(c0.tolist(), Cn[:, 0].tolist(), slack.tolist())
        if iv is None:
            return None
        lo, hi = iv
        if math.isfinite(lo) and math.isfinite(hi):
            y = 0.5 * (lo + hi)
        elif math.isfinite(lo):
            y = lo
        elif math.isfinite(hi):
            y = hi
        else:
            y = 0.0
        el = objd[:, 0].tolist()
        etiny = 1e-13 * max([1.0] + [abs(x) for x in el])
        los, his = [], []
        for b0, e in zip(obj0.tolist(), el, strict=True):
            if abs(e) <= etiny:
                los.append(b0)
                his.append(b0)
            else:
                u, w = b0 + e * lo, b0 + e * hi
                los.append(min(u, w))
                his.append(max(u, w))
        return np.array(los), np.array(his), np.array([y])
    for c in (c0, c0 + slack):
        res = polyhedron_ranges(c, Cn, obj0, objd)
        if res is not None:
            return res.lo, res.hi, res.point
    return None


def _interval(c0: list[float], a: list[float], slack: list[float]) -> tuple[float, float] | None:
    """``{y : c0_i + a_i y >= 0}`` as ``(lo, hi)`` if non-empty, else the same within ``slack``, else ``None``."""
    tiny = 1e-13 * max([1.0] + [abs(x) for x in a])
    for relax in (False, True):
        lo, hi = -math.inf, math.inf
        empty = False
        for ci, ai, si in zip(c0, a, slack, strict=True):
            t = si if relax else 0.0
            if abs(ai) <= tiny:
                if ci < -si:  # a row without y: tested within its slack
                    empty = True
                    break
            elif ai > 0:
                lo = max(lo, (-t - ci) / ai)
            else:
                hi = min(hi, (-t - ci) / ai)
        if not empty and lo <= hi:
            return lo, hi
    return None


# --------------------------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------------------------


@dataclass
class _Family:
    """A velocity family of one mode assignment, in scaled units."""

    mode: int
    v: Array
    lam: Array
    lo: Array
    hi: Array
    c0: Array
    Cn: Array
    slack: Array
    v0: Array
    Vd: Array


class ForwardModel:
    """The forward model of one contact state, prepared for many commands.

    Construction validates the state and solves, once, the linear system of every mode
    assignment for a symbolic command: velocity, forces and every equality and sign test of
    every assignment become rows of one matrix, linear in the (scaled) command. :meth:`predict`
    is then one matrix product and one comparison, plus an interval or a small polytope when forces are
    indeterminate. :func:`predict` keeps the model of the last state it saw.

    Parameters
    ----------
    state : ContactState
        ``K <= 4`` active contacts and the damping ``B`` (3x3, symmetric positive definite).
    tol : float
        Relative tolerance of every comparison (scaled to ``|v_c| = 1``, ``max(diag B) = 1``).

    Raises
    ------
    InputError
        More than four contacts, a damping matrix that is not 3x3 finite symmetric positive
        definite, or non-finite contact data.
    """

    def __init__(self, state: ContactState, *, tol: float = 1e-9) -> None:
        self.tol = tol = _check_tol(tol)
        K = len(state.contacts)
        if K > MAX_CONTACTS:
            raise InputError(f"the forward model handles at most {MAX_CONTACTS} contacts, this state has {K}")
        B = np.asarray(state.damping, dtype=float)
        if B.shape != (3, 3) or not np.all(np.isfinite(B)):
            raise InputError(f"the damping matrix must be a finite 3x3 array, got {B!r}")
        Bl = B.tolist()
        bmax = max(abs(x) for r in Bl for x in r)
        if max(abs(Bl[i][j] - Bl[j][i]) for i in range(3) for j in range(3)) > 1e-12 * bmax:
            raise InputError(f"the damping matrix must be symmetric, got {Bl}")
        m2 = Bl[0][0] * Bl[1][1] - Bl[0][1] * Bl[1][0]
        m3 = (Bl[0][0] * (Bl[1][1] * Bl[2][2] - Bl[1][2] * Bl[2][1])
              - Bl[0][1] * (Bl[1][0] * Bl[2][2] - Bl[1][2] * Bl[2][0])
              + Bl[0][2] * (Bl[1][0] * Bl[2][1] - Bl[1][1] * Bl[2][0]))
        if not (Bl[0][0] > 0 and m2 > 0 and m3 > 0):
            raise InputError(f"the damping matrix must be positive definite, got {Bl}")
        self.K = K
        self.B = B
        self._Bl = Bl
        self.beta = beta = max(Bl[0][0], Bl[1][1], Bl[2][2])
        self.Bh = Bh = B / beta
        N = np.asarray(state.N, dtype=float).reshape(3, K)
        F = np.asarray(state.F, dtype=float).reshape(3, K)
        mu = np.asarray(state.mu, dtype=float).reshape(K)
        if not (np.all(np.isfinite(N)) and np.all(np.isfinite(F)) and np.all(np.isfinite(mu))):
            raise InputError("the contact data (n', v_f, mu) must be finite")
        if np.any(mu < 0):
            raise InputError(f"friction coefficients must be >= 0, got {mu.tolist()}")
        self.N, self.F, self.mu = N, F, mu
        if K == 0:
            return
        Wh = np.linalg.inv(Bh)
        self.nhat = nhat = N / np.linalg.norm(N, axis=0)
        self.fhat = fhat = F / np.linalg.norm(F, axis=0)
        codes, used, colidx, size, sgn, pair, t_reg, t_sing, t_fam = _tables(K)
        self.codes = codes
        self._codes = [tuple(r) for r in codes.tolist()]
        nm, D = used.shape
        # Universal constraint rows (n'_k, v_f_k) and force columns (n'_k, v_f_k, n'_k -+ mu v_f_k),
        # normalized: every entry of M is then bounded by |B^-1|, and singularity is judged
        # against that natural scale (a 1x1 "n'^T B^-1 e = 0" is singular too).
        Rall = np.empty((D, 3))
        Rall[0::2] = N.T
        Rall[1::2] = F.T
        Rall /= np.linalg.norm(Rall, axis=1)[:, None]
        Call = np.empty((3, 4 * K))
        Call[:, 0::4] = N
        Call[:, 1::4] = F
        Call[:, 2::4] = N - mu * F
        Call[:, 3::4] = N + mu * F
        cnorm = np.linalg.norm(Call, axis=0)
        Call /= cnorm
        WC = Wh @ Call
        Gram = Rall @ WC
        w = float(np.max(np.abs(Wh).sum(axis=0)))  # |B^-1|_1 (scaled)
        M = np.where(pair, Gram[:, colidx].transpose(1, 0, 2), 0.0)
        ar = np.arange(D)
        M[:, ar, ar] += (~used) * w
        # Invert every assignment: batched for those that can be regular (<= 3 velocity
        # constraints), SVD (pseudo-inverse and null space) for the (near-)singular ones.
        Pinv = np.zeros((nm, D, D))
        ok = np.zeros(nm, dtype=bool)
        ri = np.flatnonzero(size <= 3)
        try:
            inv = np.linalg.inv(M[ri])
            good = np.abs(inv).sum(axis=1).max(axis=1) * w * tol < 0.1
            Pinv[ri[good]] = inv[good]
            ok[ri[good]] = True
        except np.linalg.LinAlgError:
            pass
        self.null: dict[int, Array] = {}
        for i in np.flatnonzero(~ok).tolist():
            U, S, Vt = np.linalg.svd(M[i])
            r = int(np.sum(S > tol * w))
            Pinv[i] = Vt[:r].T @ (U[:, :r].T / S[:r, None])
            if r < D:
                self.null[i] = Vt[r:].T
        Q = -Pinv @ (Rall[None, :, :] * used[:, :, None])
        VEL = WC[:, colidx].transpose(1, 0, 2) * used[:, None, :]
        # Forces from the normalized variables: lam_n_k = z_2k / |c_2k|, lam_t_k = z_2k+1 / |v_f_k|
        # (sticking) or sgn mu lam_n_k (sliding).
        inv_c = 1.0 / cnorm[colidx]
        P = np.zeros((nm, 2 * K, D))
        kk = np.arange(K)
        P[:, kk, 2 * kk] = used[:, 0::2] * inv_c[:, 0::2]
        P[:, K + kk, 2 * kk + 1] = used[:, 1::2] * inv_c[:, 1::2]
        P[:, K + kk, 2 * kk] = sgn * mu * inv_c[:, 0::2]
        self.Q, self.VEL, self.P = Q, VEL, P
        singular = np.zeros(nm, dtype=bool)
        vunique = np.ones(nm, dtype=bool)
        for j, Nn in self.null.items():
            singular[j] = True
            vn = VEL[j] @ Nn
            vunique[j] = float(np.max(np.abs(vn))) <= GROUP_FACTOR * tol * max(1.0, float(np.max(np.abs(VEL[j]))))
        self.regular = (~singular).tolist()
        vfam = singular & ~vunique
        self.vfam = vfam.tolist()
        # Everything as rows linear in the scaled command vh: X = [Vmap; Lmap] with v_o = Vmap vh,
        # lam = Lmap vh; then every output and test row is a fixed combination A @ X.
        X = np.concatenate([VEL, P], axis=1) @ Q
        X[:, 0, 0] += 1.0
        X[:, 1, 1] += 1.0
        X[:, 2, 2] += 1.0
        nl = 3 + 2 * K
        A = np.zeros((3 + 2 * K + 3 + 4 * K + 7 * K, nl))
        A[:nl, :nl] = np.eye(nl)  # v_o, lam
        A[nl:nl + 3, :3] = Bh  # reaction B (v_o - v_c) (minus B below), scaled
        o = nl + 3
        A[o:o + K, :3], A[o + K:o + 2 * K, :3] = N.T, F.T  # normal and sliding speeds
        A[o + 2 * K:o + 3 * K, :3], A[o + 3 * K:o + 4 * K, :3] = nhat.T, fhat.T  # the same, unit rows
        o += 4 * K
        for k in range(K):  # the 7 test rows of contact k
            r = o + 7 * k
            A[r, :3], A[r + 1, :3] = nhat[:, k], -nhat[:, k]
            A[r + 2, :3], A[r + 3, :3] = fhat[:, k], -fhat[:, k]
            A[r + 4, 3 + k] = 1.0
            A[r + 5, 3 + k], A[r + 5, 3 + K + k] = mu[k], -1.0
            A[r + 6, 3 + k], A[r + 6, 3 + K + k] = mu[k], 1.0
        Big = A @ X
        Big[:, nl:nl + 3] -= Bh
        self.nphys = nl + 3 + 2 * K  # rows with a physical meaning (then unit speeds, then tests)
        self.nout = o
        tests = np.where(vfam[:, None], t_fam, np.where(singular[:, None], t_sing, t_reg))
        Big[:, o:] *= tests[:, :, None]
        self.thr = -tol * np.maximum(1.0, np.abs(Big[:, o:]).sum(axis=2))
        self.Big = Big
        self.phys = np.concatenate([np.ones(3), np.full(2 * K + 3, beta), np.ones(2 * K)])
        # Statically indeterminate assignments (unique velocity): the force family's constraints.
        self.fam: dict[int, tuple[Array, Array, Array]] = {}
        for j, Nn in self.null.items():
            if not vunique[j]:
                continue
            crow: list[Array] = []
            for k, ck in enumerate(self._codes[j]):
                if ck == SEP:
                    continue
                e = np.zeros(2 * K)
                e[k] = 1.0
                crow.append(e)
                if ck == STICK:
                    for sg in (-1.0, 1.0):
                        e = np.zeros(2 * K)
                        e[k], e[K + k] = mu[k], sg
                        crow.append(e)
            Cl = np.array(crow).reshape(len(crow), 2 * K)
            Ld = P[j] @ Nn
            self.fam[j] = (Cl, Ld, Cl @ Ld)

    # ---------------------------------------------------------------------------------------

    def predict(self, v_c: Any) -> Prediction:
        """Every quasi-static motion for the commanded velocity ``v_c``.

        Parameters
        ----------
        v_c : array_like (3,)
            Commanded velocity ``(v_x, v_y, v_q)`` [length/s], finite.

        Returns
        -------
        Prediction

        Raises
        ------
        InputError
            ``v_c`` is not three finite numbers, or the result is not representable in floating
            point (a velocity or force beyond ``1.8e308``).

        Notes
        -----
        The model is positively homogeneous: ``v_c -> c v_c`` (``c > 0``) scales every velocity
        and force by ``c``. A command with ``max |v_c|`` outside ``[2^-500, 2^500]`` is scaled by
        a power of two first and the results scaled back, both exact, so that ``|v_c|^2`` neither
        overflows nor underflows: the result is that of the command ``v_c`` exactly when it is
        representable.
        """
        v = _as_velocity(v_c)
        vx, vy, vq = v.tolist()
        m = max(abs(vx), abs(vy), abs(vq))
        e = 0 if m == 0.0 or _PRESCALE_MIN <= m <= _PRESCALE_MAX else math.frexp(m)[1]
        try:
            if e or m * self.beta > _GUARD:  # an overflow is possible: detected and reported, not warned
                with np.errstate(over="ignore", invalid="ignore"):
                    pred = self._predict(np.ldexp(v, -e) if e else v)
                    return _scaled(pred, e) if e else _checked(pred)
            return _checked(self._predict(v))
        except _Overflow as exc:
            raise InputError(
                f"the predicted {exc.args[0]} for v_c = {v.tolist()} is not representable: it exceeds the largest "
                f"float 1.8e308 (|v_c|_inf = {m:.3g}, max diag(B) = {self.beta:.3g}); scale the command or the "
                "damping down") from None

    def _predict(self, v: Array) -> Prediction:
        """:meth:`predict` for a command with ``max |v|`` in ``[2^-500, 2^500]`` (or zero)."""
        vx, vy, vq = v.tolist()
        s = math.sqrt(vx * vx + vy * vy + vq * vq)
        if s == 0.0:
            s = 1.0
        K, tol = self.K, self.tol
        if K == 0:
            z = np.zeros(0)
            free = Solution(v.copy(), (), z, z.copy(), np.zeros(3), normal_speed=z.copy(), sliding_speed=z.copy())
            return Prediction("unique", (free,))
        vh = v / s
        Y = self.Big @ vh
        nout = self.nout
        idx = np.flatnonzero(np.all(Y[:, nout:] >= self.thr, axis=1)).tolist()
        families: list[_Family] = []
        # Candidates: (velocity list, output row, mode index, exact, implied modes).
        cands: list[tuple[list[float], Array | None, int, bool, tuple[int, ...]]] = []
        g0 = 3 + 2 * K + 3 + 2 * K
        for i in idx:
            if self.vfam[i]:
                fam = self._velocity_family(i, vh)
                if isinstance(fam, _Family):
                    families.append(fam)
                elif fam is not None:
                    Vl = fam.tolist()
                    cands.append((Vl, None, -1, False, self._implied(Vl, fam @ self.nhat, fam @ self.fhat)))
                continue
            y = Y[i, :nout]
            yl = y.tolist()
            Vl = yl[:3]
            cls = self._implied(Vl, yl[g0:g0 + K], yl[g0 + K:g0 + 2 * K])
            cands.append((Vl, y, i, self.regular[i] and cls == self._codes[i], cls))

        groups: list[list[tuple[list[float], Array | None, int, bool, tuple[int, ...]]]] = []
        for c in cands:
            Vl = c[0]
            g_tol = GROUP_FACTOR * tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
            for members in groups:
                Wl = members[0][0]
                if abs(Wl[0] - Vl[0]) <= g_tol and abs(Wl[1] - Vl[1]) <= g_tol and abs(Wl[2] - Vl[2]) <= g_tol:
                    members.append(c)
                    break
            else:
                groups.append([c])

        sols: list[Solution] = []
        for members in groups:
            sol = self._group_solution(members, vh, s, v)
            if sol is None:
                continue
            if families and any(self._in_family(f, sol.v_o / s) for f in families):
                continue
            sols.append(sol)
        fam_sols: list[Solution] = []
        for f in families:
            fs = self._solution(f.v, f.lam, (f.lo[3:], f.hi[3:]), (f.lo[:3], f.hi[:3]), s, v)
            if any(_same_family(fs, o) for o in fam_sols):
                continue
            fam_sols.append(fs)
        all_sols = tuple(sols + fam_sols)
        if not all_sols:
            status = "none"
        elif len(all_sols) == 1 and not fam_sols:
            status = "unique"
        else:
            status = "ambiguous"
        return Prediction(status, all_sols)

    # ---------------------------------------------------------------------------------------

    def _implied(self, V: list[float], gap: Any, slip: Any) -> tuple[int, ...]:
        """Mode of each contact implied by a (scaled) velocity alone; ``stick`` stands for the
        whole cone (touching without slip)."""
        tv = self.tol * max(1.0, abs(V[0]), abs(V[1]), abs(V[2]))
        out = []
        for g, sl in zip(gap, slip, strict=True):
            if g > tv:
                out.append(SEP)
            elif abs(sl) <= tv:
                out.append(STICK)
            else:
                out.append(SLIDE_POS if sl > 0 else SLIDE_NEG)
        return tuple(out)

    def _group_solution(self, members: list[tuple[list[float], Array | None, int, bool, tuple[int, ...]]],
                        vh: Array, s: float, v: Array) -> Solution | None:
        """The solution of a group of candidates sharing one velocity, or ``None``.

        A regular assignment whose modes are exactly those implied by its velocity has unique
        forces. A statically indeterminate one whose modes are those implied has its force
        family prepared. Otherwise the forces admissible at the group's velocity are computed.
        A regular member passed every test itself, so a group with one always has a solution.
        """
        K = self.K
        for _, y, _, ex, _ in members:
            if ex and y is not None:
                return self._solution_row(y, s, v)
        regular = [m for m in members if m[2] >= 0 and self.regular[m[2]]]
        for Vl, y, i, _, cls in members:
            if i >= 0 and y is not None and i in self.fam and cls == self._codes[i]:
                # The implied modes are this assignment's: its prepared family is F(V).
                Cl, Ld, CLd = self.fam[i]
                lam0 = y[3:3 + 2 * K]
                ff = self._family_forces(Cl @ lam0, CLd, lam0, Ld)
                if ff is not None:
                    return self._solution(np.array(Vl), ff[0], ff[1], None, s, v)
                break
        else:
            Vl = (regular or members)[0][0]
            V = np.array(Vl)
            fv = self._force_family(V, vh)
            if fv is not None:
                return self._solution(V, fv[0], fv[1], None, s, v)
        if regular and regular[0][1] is not None:  # valid by its own tests (tolerance corner)
            return self._solution_row(regular[0][1], s, v)
        return None

    def _family_forces(self, c0: Array, Cn: Array, lam0: Array,
                       Ld: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        """Representative forces and their ranges over ``{lam0 + Ld y : c0 + Cn y >= 0}`` (scaled)."""
        sf = max(1.0, float(np.max(np.abs(lam0))))
        res = _polytope(c0, Cn, lam0, Ld, np.full(c0.shape[0], self.tol * sf))
        if res is None:
            return None
        lo, hi, yv = res
        lam = lam0 + Ld @ yv
        width = float(np.max(hi - lo)) if lo.size else 0.0
        if width > GROUP_FACTOR * self.tol * sf:
            return lam, (lo, hi)
        return lam, None

    def _force_family(self, V: Array, vh: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        """Every contact force compatible with Coulomb's law at velocity ``V`` (scaled units).

        Each contact's admissible set follows from ``V``: separating -> zero; sliding -> the cone
        edge opposing the slip; touching without slip -> the whole cone. The balance
        ``G lam = B (V - v_c)`` restricted to those sets is solved; a null space gives a family.

        Returns
        -------
        (lam, ranges) or None
            ``lam`` (2K,) ``[lam_n, lam_t]``; ``ranges = (lo, hi)`` (each (2K,)) when the family
            is more than a point, else ``None``; ``None`` when no admissible force balances.
        """
        K, tol = self.K, self.tol
        cls = self._implied(V.tolist(), (V @ self.nhat).tolist(), (V @ self.fhat).tolist())
        cols: list[Array] = []
        prow: list[tuple[int, int, float]] = []  # (lam index, variable, coefficient)
        m = 0
        for k, ck in enumerate(cls):
            if ck == SEP:
                continue
            if ck == STICK:
                cols += [self.N[:, k], self.F[:, k]]
                prow += [(k, m, 1.0), (K + k, m + 1, 1.0)]
                m += 2
            else:
                sg = -1.0 if ck == SLIDE_POS else 1.0
                cols.append(self.N[:, k] + sg * self.mu[k] * self.F[:, k])
                prow += [(k, m, 1.0), (K + k, m, sg * self.mu[k])]
                m += 1
        g = self.Bh @ (V - vh)
        gs = max(1.0, float(np.linalg.norm(g)))
        if m == 0:
            if float(np.linalg.norm(g)) <= 10 * tol * gs:
                return np.zeros(2 * K), None
            return None
        H = np.stack(cols, axis=1)
        hn = np.linalg.norm(H, axis=0)
        U, S, Vt = np.linalg.svd(H / hn)
        r = int(np.sum(S > tol * max(1.0, float(S[0]))))
        z0 = Vt[:r].T @ ((U[:, :r].T @ g) / S[:r]) / hn
        if float(np.linalg.norm(H @ z0 - g)) > 10 * tol * gs:
            return None
        Nn = Vt[r:].T / hn[:, None]
        P = np.zeros((2 * K, m))
        for li, var, coef in prow:
            P[li, var] += coef
        Cl: list[Array] = []
        for k, ck in enumerate(cls):
            if ck == SEP:
                continue
            e = np.zeros(2 * K)
            e[k] = 1.0
            Cl.append(e)
            if ck == STICK:
                for sg in (-1.0, 1.0):
                    e = np.zeros(2 * K)
                    e[k], e[K + k] = self.mu[k], sg
                    Cl.append(e)
        C = np.array(Cl)
        lam0, Ld = P @ z0, P @ Nn
        return self._family_forces(C @ lam0, C @ Ld, lam0, Ld)

    def _velocity_family(self, i: int, vh: Array) -> _Family | Array | None:
        """The solution polytope of a singular assignment whose velocity is not unique.

        Returns a :class:`_Family`, or the single velocity when the polytope pins it, or ``None``.
        """
        K, tol = self.K, self.tol
        code = self._codes[i]
        Nn = self.null[i]
        z0 = self.Q[i] @ vh
        VEL, P = self.VEL[i], self.P[i]
        v0, Vd = vh + VEL @ z0, VEL @ Nn
        l0, Ld = P @ z0, P @ Nn
        sv = max(1.0, float(np.max(np.abs(v0))))
        sf = max(1.0, float(np.max(np.abs(l0))))
        c0: list[float] = []
        rows: list[Array] = []
        slack: list[float] = []

        def add(a: float, row: Array, t: float) -> None:
            c0.append(a)
            rows.append(row)
            slack.append(t)

        for k, ck in enumerate(code):
            nk, fk = self.nhat[:, k], self.fhat[:, k]
            if ck == SEP:
                add(float(nk @ v0), nk @ Vd, tol * sv)
                continue
            add(float(l0[k]), Ld[k], tol * sf)
            if ck == STICK:
                mk = float(self.mu[k])
                add(mk * l0[k] - l0[K + k], mk * Ld[k] - Ld[K + k], tol * sf)
                add(mk * l0[k] + l0[K + k], mk * Ld[k] + Ld[K + k], tol * sf)
            elif ck == SLIDE_POS:
                add(float(fk @ v0), fk @ Vd, tol * sv)
            else:
                add(-float(fk @ v0), -(fk @ Vd), tol * sv)
        c0a, Cn, sl = np.array(c0), np.array(rows).reshape(len(rows), Nn.shape[1]), np.array(slack)
        res = _polytope(c0a, Cn, np.concatenate([v0, l0]), np.vstack([Vd, Ld]), sl)
        if res is None:
            return None
        lo, hi, y = res
        vv, ll = v0 + Vd @ y, l0 + Ld @ y
        if float(np.max(hi[:3] - lo[:3])) <= GROUP_FACTOR * tol * sv:
            return vv
        return _Family(i, vv, ll, lo, hi, c0a, Cn, sl, v0, Vd)

    def _in_family(self, f: _Family, V: Array) -> bool:
        """Whether scaled velocity ``V`` belongs to the velocity family ``f``."""
        t = GROUP_FACTOR * self.tol * max(1.0, float(np.max(np.abs(V))))
        d = V - f.v0
        # |v0 + Vd y - V| <= t:  (Vd y - d >= -t) and (d - Vd y >= -t)
        c0 = np.concatenate([f.c0, -d, d])
        Cn = np.vstack([f.Cn, f.Vd, -f.Vd])
        sl = np.concatenate([f.slack, np.full(6, t)])
        return _polytope(c0, Cn, np.zeros(0), np.zeros((0, Cn.shape[1])), sl) is not None

    def _labels(self, lam_n: list[float], tf: float, slip: list[float], tv: float) -> tuple[str, ...]:
        return tuple("separate" if ln <= tf else "stick" if abs(sl) <= tv else "slide+" if sl > 0 else "slide-"
                     for ln, sl in zip(lam_n, slip, strict=True))

    def _residual(self, v: Array, v_o: Array, reaction: Array) -> float:
        Bl = self._Bl
        d = (v - v_o).tolist()
        r = reaction.tolist()
        return math.hypot(*(Bl[i][0] * d[0] + Bl[i][1] * d[1] + Bl[i][2] * d[2] + r[i] for i in range(3)))

    def _solution_row(self, y: Array, s: float, v: Array) -> Solution:
        """A :class:`Solution` from a regular assignment's output row (unique forces)."""
        K, tol = self.K, self.tol
        ph = (y[:self.nphys] * s) * self.phys  # in this order: s beta may overflow where the forces do not
        yl = y.tolist()
        Vl, lam = yl[:3], yl[3:3 + 2 * K]
        g0 = 3 + 2 * K + 3 + 2 * K
        tv = tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
        tf = tol * max(1.0, max(abs(x) for x in lam))
        modes = self._labels(lam[:K], tf, yl[g0 + K:g0 + 2 * K], tv)
        v_o, reaction = ph[:3], ph[3 + 2 * K:6 + 2 * K]
        # The reaction is -B (v_c - v_o) by construction; report the balance residual of the forces.
        lam_n, lam_t = ph[3:3 + K], ph[3 + K:3 + 2 * K]
        reaction = self.N @ lam_n + self.F @ lam_t
        return Solution(v_o, modes, lam_n, lam_t, reaction, False, None, None, None,
                        ph[6 + 2 * K:6 + 3 * K], ph[6 + 3 * K:6 + 4 * K], self._residual(v, v_o, reaction))

    def _solution(self, V: Array, lam: Array, rng: tuple[Array, Array] | None, vrng: tuple[Array, Array] | None,
                  s: float, v: Array) -> Solution:
        """A :class:`Solution` in physical units from scaled velocity and forces."""
        K, tol = self.K, self.tol
        beta = self.beta
        v_o = V * s
        ln, lt = (lam[:K] * s) * beta, (lam[K:] * s) * beta  # s beta may overflow where the forces do not
        reaction = self.N @ ln + self.F @ lt
        Vl, ll = V.tolist(), lam.tolist()
        tv = tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
        tf = tol * max([1.0] + [abs(x) for x in ll])
        modes = self._labels(ll[:K], tf, (V @ self.fhat).tolist(), tv)
        lam_n_range = lam_t_range = v_o_range = None
        if rng is not None:
            lo, hi = rng
            if _largest_finite(lo, hi) * s * beta > _FLOAT_MAX:
                raise _Overflow("range of the contact forces")
            lam_n_range = (np.column_stack([lo[:K], hi[:K]]) * s) * beta
            lam_t_range = (np.column_stack([lo[K:], hi[K:]]) * s) * beta
        if vrng is not None:
            if _largest_finite(*vrng) * s > _FLOAT_MAX:
                raise _Overflow("range of v_o")
            v_o_range = np.column_stack(vrng) * s
        return Solution(v_o, modes, ln, lt, reaction, rng is not None or vrng is not None, lam_n_range, lam_t_range,
                        v_o_range, self.N.T @ v_o, self.F.T @ v_o, self._residual(v, v_o, reaction))


#: Commands with ``max |v_c|`` outside ``[_PRESCALE_MIN, _PRESCALE_MAX]`` are predicted scaled by
#: a power of two (:meth:`ForwardModel.predict`): their squares would leave the normal floats.
_PRESCALE_MIN, _PRESCALE_MAX = 2.0**-500, 2.0**500
#: Below ``max |v_c| max(diag B) = _GUARD`` no velocity or force can overflow (in the scaled
#: units of the mode systems every value is far below ``1e100``), so numpy's overflow warnings
#: need not be silenced (:meth:`ForwardModel.predict`); the results are checked in any case.
_GUARD = 1e200

_POINT_FIELDS = ("v_o", "lam_n", "lam_t", "reaction", "normal_speed", "sliding_speed")
_RANGE_FIELDS = ("lam_n_range", "lam_t_range", "v_o_range")
_FIELD_NAMES = {"v_o": "velocity v_o", "lam_n": "normal force lam_n", "lam_t": "tangential force lam_t",
                "reaction": "reaction", "normal_speed": "normal speed n'.v_o", "sliding_speed": "sliding speed v_f.v_o",
                "lam_n_range": "range of lam_n", "lam_t_range": "range of lam_t", "v_o_range": "range of v_o"}


class _Overflow(Exception):
    """A velocity or force of a prediction is beyond the floats; ``args[0]`` says which."""


_FLOAT_MAX = float(np.finfo(float).max)


def _largest_finite(lo: Array, hi: Array) -> float:
    """``max |x|`` over the finite entries of ``lo`` and ``hi`` (0 if none)."""
    return max([abs(x) for x in lo.tolist() + hi.tolist() if -math.inf < x < math.inf], default=0.0)


def _checked(pred: Prediction) -> Prediction:
    """``pred``, after checking that every velocity and force is finite (else :class:`_Overflow`).

    Infinite range ends are checked where they are formed (:meth:`ForwardModel._solution`). The
    residual ``|B (v_c - v_o) + N lam_n + F lam_t|`` (``B`` positive definite, ``hypot``) is finite
    only when ``v_o``, the forces and the reaction are; the speeds are checked one by one.
    """
    isfinite = math.isfinite
    for sol in pred.solutions:
        if not (isfinite(sol.residual) and all(map(isfinite, sol.normal_speed.tolist()))
                and all(map(isfinite, sol.sliding_speed.tolist()))):
            bad = [f for f in _POINT_FIELDS if not np.isfinite(getattr(sol, f)).all()]
            raise _Overflow(_FIELD_NAMES[bad[0]] if bad else "balance residual")
    return pred


def _scaled(pred: Prediction, e: int) -> Prediction:
    """``pred`` with every velocity and force times ``2^e`` (exact); :class:`_Overflow` if one is not finite.

    A range end may be infinite (an unbounded family) only where it is infinite in ``pred``.
    """
    out = []
    for sol in pred.solutions:
        vals: dict[str, Any] = {}
        for name in _POINT_FIELDS + _RANGE_FIELDS:
            a = getattr(sol, name)
            if a is None:
                vals[name] = None
                continue
            b = np.ldexp(a, e)
            if not np.array_equal(np.isfinite(b), np.isfinite(a) if name in _RANGE_FIELDS else np.ones(a.shape, bool)):
                raise _Overflow(_FIELD_NAMES[name])
            vals[name] = b
        res = float(np.ldexp(sol.residual, e))
        if not math.isfinite(res):
            raise _Overflow("balance residual")
        out.append(replace(sol, residual=res, **vals))
    return Prediction(pred.status, tuple(out))


def _same_family(a: Solution, b: Solution) -> bool:
    def close(x: Array | None, y: Array | None) -> bool:
        if x is None or y is None:
            return x is y
        with np.errstate(invalid="ignore"):
            return bool(np.all((x == y) | (np.abs(x - y) <= 1e-7 * (1.0 + np.abs(x)))))

    return close(a.v_o_range, b.v_o_range) and close(a.lam_n_range, b.lam_n_range) and close(a.lam_t_range,
                                                                                             b.lam_t_range)


# --------------------------------------------------------------------------------------------
# Public entry point with a one-state cache
# --------------------------------------------------------------------------------------------

_last: list[Any] = [None, None, None, None]  # weakref(state), tol, damping bytes, model


def forward_model(state: ContactState, *, tol: float = 1e-9) -> ForwardModel:
    """The :class:`ForwardModel` of ``state``, reused when ``state`` is the last one seen.

    States are treated as immutable (they are frozen dataclasses); the damping matrix is
    compared by value as a safeguard.
    """
    ref, t, bb, model = _last
    damping = np.asarray(state.damping)
    key = damping.tobytes()
    if ref is not None and ref() is state and t == tol and bb == key:
        return model
    model = ForwardModel(state, tol=tol)
    try:
        _last[:] = [weakref.ref(state), tol, key, model]
    except TypeError:  # not weak-referenceable: do not cache
        pass
    return model


#: Implementation :func:`predict` uses when ``method`` is not given: ``"auto"`` (the fast path of
#: :mod:`synth.forward.fast` for ``K <= 2`` contacts, falling back to the reference
#: :class:`ForwardModel` for degenerate or borderline cases) or ``"reference"`` (always the
#: :class:`ForwardModel`). Set from the environment variable ``SYNTH_FORWARD`` at import.
DEFAULT_METHOD: str = os.environ.get("SYNTH_FORWARD", "auto")

METHODS: tuple[str, ...] = ("auto", "reference")

_fast: list[Any] = []  # synth.forward.fast.predict_fast, imported on first use (it imports this module)


def predict(state: ContactState, v_c: Any, *, tol: float = 1e-9, method: str | None = None) -> Prediction:
    """Every quasi-static motion of the object under damping control for command ``v_c``.

    Solves ``B (v_c - v_o) + sum_k (lam_n_k n'_k + lam_t_k v_f_k) = 0`` with exact Coulomb friction
    at every contact (separate / stick / slide+ / slide-, see the module docstring) by enumerating
    the ``4**K`` mode assignments.

    Parameters
    ----------
    state : ContactState
        Active contacts (``0 <= K <= 4``) with ``n'``, ``v_f``, ``mu``, and the damping ``B`` (3x3 SPD).
    v_c : array_like (3,)
        Commanded velocity ``(v_x, v_y, v_q)`` in generalized coordinates [length/s].
    tol : float
        Relative tolerance (default ``1e-9``) of the sign and equality tests, applied to the
        problem scaled to ``|v_c| = 1`` and ``max(diag B) = 1``.
    method : {"auto", "reference"}, optional
        ``"auto"``: for ``K <= 2`` contacts, :func:`synth.forward.fast.predict_fast` (plain-float
        enumeration for one command, no per-state preparation; the same result), which hands
        degenerate and borderline cases to the reference; ``"reference"``: always the prepared
        :class:`ForwardModel` (cached for the last state). Default :data:`DEFAULT_METHOD`
        (``"auto"``, or the environment variable ``SYNTH_FORWARD``).

    Returns
    -------
    Prediction
        ``status`` ``"unique"``, ``"ambiguous"`` or ``"none"`` and the distinct solutions.

    Raises
    ------
    InputError
        ``v_c`` is not three finite numbers, ``tol`` is not in ``(0, 1)``, the state is
        invalid (more than four contacts, damping not SPD, non-finite data), or ``method`` is
        not one of :data:`METHODS`.

    Examples
    --------
    >>> from synth import load_problem
    >>> from synth.geometry.state import contact_state
    >>> st = contact_state(load_problem("problems/box-on-table.toml"))  # doctest: +SKIP
    >>> predict(st, [1.0, -0.5, 0.0]).status  # doctest: +SKIP
    'unique'
    """
    m = DEFAULT_METHOD if method is None else method
    if m == "auto":
        if len(state.contacts) <= 2:
            if not _fast:
                from synth.forward.fast import predict_fast

                _fast.append(predict_fast)
            pred = _fast[0](state, v_c, tol=tol)
            if pred is not None:
                return pred
    elif m != "reference":
        src = "method" if method is not None else "SYNTH_FORWARD"
        raise InputError(f"{src} must be one of {', '.join(METHODS)}, got {m!r}")
    return forward_model(state, tol=tol).predict(v_c)
