r"""The command QP, built as data (matrices you can inspect) and solved through qpsolvers.

Variables ``x = (v_c, lam^1, ..., lam^S)``: the command (3) and, per scenario ``s``, the contact
forces of the desired modes (one normal force per sliding contact, reacting along its sliding
cone edge ``d_k = n'_k - sigma_k mu_k v_f_k``; a normal and a tangential force per sticking
contact). The predicted motion is ``v_o^s = v_c + B^{-1} G^s lam^s``. Then

.. math::

    \min_x \; \sum_s \|v_o^s - v_t\|^2 + w_f\, \textrm{push}^2 \sum_{s,j}
        \Big(\frac{\lambda^s_j - \lambda^*_j}{\lambda^*_j}\Big)^2

subject to, for every scenario and contact, ``n'_k . v_o^s = 0`` (contact held),
``v_f_k . v_o^s = 0`` (sticking contacts), ``sigma_k v_f_k . v_o^s >= s_min_k`` (sliding in the
intended sense), ``lam_n >= f_min_k`` and ``|lam_t| <= mu lam_n``. ``lam^*`` is the target force
distribution: the reaction ``g* = s * unit(sum_k beta_k d_k / |d_k|)`` (sticking contacts use
``n'_k``), scaled so that ``|B^{-1} g*| = push``. With ``B = b I``, no uncertainty and every contact
sliding, the optimum is ``v_c = v_t - push * unit(...)``: the closed form of Props. 6 and 8. (For a
sticking contact the QP aims at the cone's axis ``n'``, where Prop. 6 pushes along its edge ``e_plus``,
which leaves no friction margin.)
"""

from __future__ import annotations

import functools
import math
import operator
import time
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import vec3
from .command import SLIDING_SENSE, SolverInfo
from .errors import IllPosedError, SolverError
from .state import ContactState

Array = NDArray[np.float64]

#: Default backend: dense, active-set, exact.
DEFAULT_SOLVER = "daqp"


@dataclass(frozen=True, slots=True)
class Column:
    """One force variable: scenario ``s``, contact ``k``, ``kind`` ``"n"`` or ``"t"``, at ``x[index]``."""

    s: int
    k: int
    kind: str
    index: int


@dataclass
class CommandQP:
    """The QP ``min 1/2 x'Px + q'x  s.t.  Gx <= h, Ax = b`` and how to read its solution.

    Attributes
    ----------
    P, q, G, h, A, b : arrays
        qpsolvers' standard form.
    columns : list of Column
        Meaning of every force variable (after the 3 entries of ``v_c``).
    velocity_maps : list of array (3, n)
        ``v_o^s = V_s x`` for every scenario.
    targets : array
        ``lam*`` per contact force of one scenario.
    command_map : array (3, n) or None
        ``v_c = command_map @ x``; None when ``v_c`` is ``x[:3]`` (see :meth:`command`).
    """

    P: Array
    q: Array
    G: Array
    h: Array
    A: Array
    b: Array
    columns: list[Column]
    velocity_maps: list[Array]
    targets: Array
    extras: dict[str, Any] = field(default_factory=dict)
    command_map: Array | None = None

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.P.shape[0])

    def command(self, x: Array) -> Array:
        """The command ``v_c`` [length/s], shape (3,), at the solution ``x``."""
        return x[:3] if self.command_map is None else self.command_map @ x

    @cached_property
    def stacked(self) -> tuple[Array, Array, Array, NDArray[np.intc]]:
        """The daqp form ``bl <= C x <= bu``: ``C = [G; A]``, ``bu = [h; b]``, ``bl = [-1e30; b]`` and
        ``sense`` (0 for inequality rows, 5 for equality rows)."""
        mi, me = self.G.shape[0], self.A.shape[0]
        C = np.empty((mi + me, self.n))
        C[:mi] = self.G
        C[mi:] = self.A
        bu = np.concatenate((self.h, self.b))
        bl = np.concatenate((np.full(mi, -1e30), self.b))
        sense = np.zeros(mi + me, dtype=np.intc)
        sense[mi:] = 5
        return C, bu, bl, sense

    @cached_property
    def scale(self) -> float:
        """``max(|q|_inf, |h|_inf)``: the size the KKT residuals are judged against."""
        return max(float(abs(self.q).max()), float(abs(self.h).max()) if self.h.size else 0.0)


def reaction_columns(state: ContactState, modes: tuple[str, ...]) -> tuple[Array, list[tuple[int, str]]]:
    """Force directions of the desired modes, shape ``(3, m)``, and their ``(contact, kind)``.

    Sliding contact ``k`` with sense ``sigma``: one column ``n'_k - sigma mu_k v_f_k``.
    Sticking contact: columns ``n'_k`` and ``v_f_k``.
    """
    cols, meta = reaction_columns_t(state, modes)
    return np.array(cols).T, meta


def force_targets(state: ContactState, modes: tuple[str, ...], push: float,
                  beta: tuple[float, ...]) -> Array:
    """Target forces ``lam*`` (one per column of :func:`reaction_columns`).

    The target reaction is ``g* = s * unit(sum_k beta_k d_hat_k)`` with ``d_k`` the sliding cone
    edge (or ``n'_k`` when sticking) and ``s`` such that ``|B^{-1} g*| = push``; its split over the
    contacts is ``lam*_k = s beta_k / (|d_k| |sum_j beta_j d_hat_j|)``; tangential forces of
    sticking contacts get target 0.
    """
    cols, meta = reaction_columns_t(state, modes)
    return np.array(force_targets_t(state, cols, meta, push, beta))


def force_targets_t(state: ContactState, cols: list[tuple[float, float, float]], meta: list[tuple[int, str]],
                    push: float, beta: tuple[float, ...]) -> list[float]:
    """:func:`force_targets` from the reaction columns (the normal columns are the ``d_k``)."""
    ds = [c for c, (_, kind) in zip(cols, meta, strict=True) if kind == "n"]
    dn = [vec3.norm(d) for d in ds]
    w0 = w1 = w2 = 0.0
    for k, d in enumerate(ds):
        a = beta[k] / dn[k]
        w0 += a * d[0]
        w1 += a * d[1]
        w2 += a * d[2]
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    (W00, W01, W02), (W10, W11, W12), (W20, W21, W22) = state.W_rows
    s = push * nw / math.hypot(W00 * w0 + W01 * w1 + W02 * w2, W10 * w0 + W11 * w1 + W12 * w2,
                               W20 * w0 + W21 * w1 + W22 * w2)
    return [s * beta[k] / (dn[k] * nw) if kind == "n" else 0.0 for k, kind in meta]


def build_command_qp(states: list[ContactState], modes: tuple[str, ...], v_t: Array, targets: Array, *,
                     push: float, force_weight: float = 0.1, f_min: Array | None = None,
                     s_min: Array | None = None, weights: Array | None = None) -> CommandQP:
    """Build the command QP over scenario states (the first is the nominal one).

    Parameters
    ----------
    states : list of ContactState
        The contact state in each scenario (same contacts, perturbed geometry and friction).
    modes : tuple of str
        Desired mode per contact.
    v_t : array (3,)
        Desired motion [length/s].
    targets : array (m,)
        ``lam*`` per force column of one scenario (see :func:`force_targets`).
    push : float
        Scale of the force term [length/s].
    force_weight : float
        ``w_f``: weight of the force targets against velocity tracking.
    f_min : array (K,), optional
        Minimum normal force per contact (default 0).
    s_min : array (K,), optional
        Minimum sliding speed in the intended sense per sliding contact [length/s] (default 0).
    weights : array (S,), optional
        Scenario weights in the objective (default: 1 for every scenario).
    """
    K = len(modes)
    S = len(states)
    L = _layout(modes, S)
    m, n, slide, stick = L.m, L.n, L.slide, L.stick
    # per scenario and contact: n', v_f, mu  -> (S, K, 3), (S, K, 3), (S, K)
    sc = np.stack([st.frame_rows for st in states])
    Np, Vf, mu = sc[:, :, 0:3], sc[:, :, 3:6], sc[:, :, 6]
    # reaction columns (S, m, 3): n' - sigma mu v_f for a normal force (n' when sticking), v_f for a tangential one
    Gc = L.a_n * Np[:, L.kcol] + (L.b0 + L.b1 * mu[:, L.kcol])[:, :, None] * Vf[:, L.kcol]
    WG = Gc @ states[0].W.T  # B^-1 times each column
    # V_s = [I | 0 .. (W G_s) in block s .. 0], stacked (S, 3, n)
    V = np.zeros((S, 3, n))
    V[:, L.i3, L.i3] = 1.0
    V[:, :, 3:].reshape(S, 3, S, m)[L.ar, :, L.ar, :] = WG.transpose(0, 2, 1)
    tg = np.asarray(targets, dtype=float)
    tl = tg.tolist()
    tmax = max(max(tl), -min(tl), 1e-300)
    cd = force_weight * push * push / np.where(tg != 0, tg * tg, tmax * tmax)
    w2 = 2.0 * (np.ones(S) if weights is None else np.asarray(weights, dtype=float))
    Vw = (V * np.sqrt(w2)[:, None, None]).reshape(3 * S, n)
    P = Vw.T @ Vw
    P[L.blk, L.blk] += np.outer(w2, cd).ravel()
    q = -(np.outer(w2, v_t).ravel() @ V.reshape(3 * S, n))
    q[3:] -= np.outer(w2, cd * tg).ravel()
    # daqp's stacked form C = [G; A] is filled in place; G and A are views of it
    req = K + len(stick)
    mi, me = S * L.rows, S * req
    C = np.zeros((mi + me, n))
    # inequality rows per scenario: -lam_n <= -f_min, -sigma v_f . v_o <= -s_min (sliding),
    # lam_t - mu lam_n <= 0 and -lam_t - mu lam_n <= 0 (sticking)
    Gm = C[:mi].reshape(S, L.rows, n)
    Gm[L.unit_s, L.unit_r, L.unit_c] = L.unit_v
    if L.ns:
        Gm[:, K:K + L.ns] = (L.neg_sig_slide * Vf[:, slide]) @ V
    if L.nt:
        Gm[L.mu_s, L.mu_r, L.mu_c] = -np.concatenate((mu[:, stick], mu[:, stick]), axis=1)
    # equality rows per scenario: n'_k . v_o (all k), then v_f_k . v_o (sticking k)
    np.matmul(np.concatenate((Np, Vf[:, stick]), axis=1), V, out=C[mi:].reshape(S, req, n))
    hs = np.zeros(L.rows)
    if f_min is not None:
        hs[:K] = -np.asarray(f_min, dtype=float)
    if s_min is not None and L.ns:
        hs[K:K + L.ns] = -np.asarray(s_min, dtype=float)[slide]
    bu = np.zeros(mi + me)
    bu[:mi].reshape(S, L.rows)[:] = hs
    qp = CommandQP(P, q, C[:mi], bu[:mi], C[mi:], bu[mi:], list(L.columns), list(V), tg)
    bl, sense = bounds_and_sense(mi, me)
    qp.__dict__["stacked"] = (C, bu, bl, sense)
    ql = q.tolist()
    hl = hs.tolist()
    qp.__dict__["scale"] = max(max(ql), -min(ql), max(hl) if hl else 0.0, -min(hl) if hl else 0.0)
    return qp


@dataclass(frozen=True)
class _Layout:
    """Index arrays of the command QP that depend only on the modes and the number of scenarios."""

    m: int
    n: int
    rows: int
    ns: int
    nt: int
    slide: NDArray[np.intp]
    stick: NDArray[np.intp]
    kcol: NDArray[np.intp]
    a_n: Array
    b0: Array
    b1: Array
    i3: NDArray[np.intp]
    ar: NDArray[np.intp]
    blk: NDArray[np.intp]
    neg_sig_slide: Array
    unit_s: NDArray[np.intp]
    unit_r: NDArray[np.intp]
    unit_c: NDArray[np.intp]
    unit_v: Array
    mu_s: NDArray[np.intp]
    mu_r: NDArray[np.intp]
    mu_c: NDArray[np.intp]
    columns: tuple[Column, ...]


@functools.lru_cache(maxsize=256)
def _layout(modes: tuple[str, ...], S: int) -> _Layout:
    K = len(modes)
    sig = np.array([SLIDING_SENSE[mo] for mo in modes], dtype=float)
    slide, stick = np.flatnonzero(sig != 0), np.flatnonzero(sig == 0)
    kinds = force_columns(modes)
    m = len(kinds)
    n = 3 + S * m
    kcol = np.array([k for k, _ in kinds])
    is_n = np.array([kind == "n" for _, kind in kinds])
    ncol, tcol = np.flatnonzero(is_n), np.flatnonzero(~is_n)
    ns, nt = len(slide), len(stick)
    rows = K + ns + 2 * nt
    ar = np.arange(S)
    base = 3 + ar[:, None] * m
    # unit entries of the inequality rows: -1 on lam_n (rows 0..K), +1 / -1 on lam_t (the two sticking blocks)
    unit: list[tuple[int, int, int, float]] = []  # (scenario, row, column, value)
    mus: list[tuple[int, int, int]] = []  # where -mu goes: (scenario, row, column of lam_n)
    for s in range(S):
        unit += [(s, k, 3 + s * m + int(ncol[k]), -1.0) for k in range(K)]
        for blk_i, sgn in enumerate((1.0, -1.0)):
            for i, k in enumerate(stick):
                r = K + ns + blk_i * nt + i
                unit.append((s, r, 3 + s * m + int(tcol[i]), sgn))
                mus.append((s, r, 3 + s * m + int(ncol[k])))
    us, ur, uc, uv = (list(t) for t in zip(*unit, strict=True))
    ms, mr, mc = (list(t) for t in zip(*mus, strict=True)) if mus else ([], [], [])
    mu_shape = (S, 2 * nt)
    return _Layout(
        m, n, rows, ns, nt, slide, stick, kcol,
        np.where(is_n, 1.0, 0.0)[None, :, None], np.where(is_n, 0.0, 1.0)[None, :],
        np.where(is_n, -sig[kcol], 0.0)[None, :], np.arange(3), ar, (base + np.arange(m)[None, :]).ravel(),
        -sig[slide][None, :, None], np.array(us, dtype=np.intp), np.array(ur, dtype=np.intp),
        np.array(uc, dtype=np.intp), np.array(uv), np.array(ms, dtype=np.intp).reshape(mu_shape),
        np.array(mr, dtype=np.intp).reshape(mu_shape), np.array(mc, dtype=np.intp).reshape(mu_shape),
        tuple(Column(s, k, kind, 3 + s * m + j) for s in range(S) for j, (k, kind) in enumerate(kinds)))


def build_nominal_qp(state: ContactState, modes: tuple[str, ...], v_t: Array, targets: Array, *, push: float,
                     force_weight: float = 0.1) -> CommandQP:
    """The single-scenario QP of :func:`build_command_qp` (no margins), posed in ``y = (v_o, lam)``.

    With one scenario the predicted motion ``v_o = v_c + W G lam`` (``W = B^-1``, ``G`` the reaction
    columns) is as good a variable as ``v_c``: the map ``x = (v_c, lam) = T y``,
    ``T = [[I, -W G], [0, I]]``, is invertible, so this is the same QP in other coordinates, with the
    same optimum (``tests/test_qp.py``). In them the objective is diagonal,
    ``|v_o - v_t|^2 + sum_j c_j (lam_j - lam*_j)^2``, the constraints involve ``v_o`` or ``lam``
    alone, and ``B`` only enters the command ``v_c = command_map @ y = v_o - W G lam``: a build of a
    few lists at control rate.

    Raises IllPosedError (see :func:`check_presses`) for a sliding contact whose reaction does not
    press it, where the QP would be meaningless (:func:`build_command_qp` leaves that check to its caller).
    """
    return build_nominal_qp_t(state, modes, (float(v_t[0]), float(v_t[1]), float(v_t[2])), push=push,
                              force_weight=force_weight, targets=targets.tolist())


class NominalParts(NamedTuple):
    """The nominal QP of :func:`build_nominal_qp` as the arrays daqp takes and the lists they came from."""

    P: Array
    q: Array
    C: Array
    bu: Array
    mi: int
    meta: list[tuple[int, str]]
    WG: list[tuple[float, float, float]]
    targets: list[float]
    scale: float
    PCq: Array
    bl: Array
    sense: NDArray[np.intc]


def build_nominal_qp_t(state: ContactState, modes: tuple[str, ...], vt: tuple[float, float, float], *, push: float,
                       force_weight: float = 0.1, beta: tuple[float, ...] = (1.0, 1.0),
                       targets: list[float] | None = None) -> CommandQP:
    """:func:`build_nominal_qp` on plain floats: :func:`nominal_parts` as a :class:`CommandQP`."""
    pa = nominal_parts(state, modes, vt, push=push, force_weight=force_weight, beta=beta, targets=targets)
    n, mi, WG = pa.P.shape[0], pa.mi, pa.WG
    T = np.array([[1.0, 0.0, 0.0] + [-w[0] for w in WG], [0.0, 1.0, 0.0] + [-w[1] for w in WG],
                  [0.0, 0.0, 1.0] + [-w[2] for w in WG]])
    C, bu = pa.C, pa.bu.copy()  # pa.bu is shared between calls (read-only there); the QP's h and b are its own
    qp = CommandQP(pa.P, pa.q, C[:mi], bu[:mi], C[mi:], bu[mi:],
                   [Column(0, k, kind, 3 + j) for j, (k, kind) in enumerate(pa.meta)], [_selector(n)],
                   np.array(pa.targets), command_map=T)
    # daqp's stacked form and the residual scale, from the same lists (see CommandQP.stacked)
    qp.__dict__["stacked"] = (C, bu, *bounds_and_sense(mi, C.shape[0] - mi))
    qp.__dict__["scale"] = pa.scale
    return qp


def nominal_parts(state: ContactState, modes: tuple[str, ...], vt: tuple[float, float, float], *, push: float,
                  force_weight: float = 0.1, beta: tuple[float, ...] = (1.0, 1.0),
                  targets: list[float] | None = None) -> NominalParts:
    """The nominal QP's arrays on plain floats (the control-rate path), one pass over the contacts.

    Without ``targets`` they are :func:`force_targets` with weights ``beta``. Raises IllPosedError
    (see :func:`check_presses`) for a sliding contact whose reaction does not press it.
    """
    (W00, W01, W02), (W10, W11, W12), (W20, W21, W22) = state.W_rows
    contacts = state.contacts
    tp = _nominal_template(modes)
    meta = tp.meta
    WG: list[tuple[float, float, float]] = []  # W d per reaction column d
    dn: list[float] = []  # |d| of the normal columns
    ds: list[tuple[float, float, float]] = []
    vals: list[float] = []  # the entries of C that depend on the state, in the template's order
    for k, mo in enumerate(modes):
        g = contacts[k].scalars
        sig = SLIDING_SENSE[mo]
        n0, n1, n2 = g.nx, g.ny, g.nq / g.rho
        f0, f1, f2 = g.ny, -g.nx, g.vq / g.rho
        s = -sig * g.mu
        d = (n0 + s * f0, n1 + s * f1, n2 + s * f2)
        Wd = (W00 * d[0] + W01 * d[1] + W02 * d[2], W10 * d[0] + W11 * d[1] + W12 * d[2],
              W20 * d[0] + W21 * d[1] + W22 * d[2])
        WG.append(Wd)
        ds.append(d)
        dn.append(math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
        if sig != 0:
            if n0 * Wd[0] + n1 * Wd[1] + n2 * Wd[2] <= 0:
                check_presses(k, mo, n0 * Wd[0] + n1 * Wd[1] + n2 * Wd[2])
            vals += (n0, n1, n2, -sig * f0, -sig * f1, -sig * f2)
        else:
            WG.append((W00 * f0 + W01 * f1 + W02 * f2, W10 * f0 + W11 * f1 + W12 * f2, W20 * f0 + W21 * f1 + W22 * f2))
            vals += (n0, n1, n2, f0, f1, f2, -g.mu, -g.mu)
    if targets is None:
        bet = beta if len(modes) == 2 else (1.0,) * len(modes)
        w0 = w1 = w2 = 0.0
        for k, d in enumerate(ds):
            a = bet[k] / dn[k]
            w0 += a * d[0]
            w1 += a * d[1]
            w2 += a * d[2]
        nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        sc = push * nw / math.hypot(W00 * w0 + W01 * w1 + W02 * w2, W10 * w0 + W11 * w1 + W12 * w2,
                                    W20 * w0 + W21 * w1 + W22 * w2)
        tg = [sc * bet[k] / (dn[k] * nw) if kind == "n" else 0.0 for k, kind in meta]
    else:
        tg = targets
    tmax = max(max(tg), -min(tg))
    ws = 2.0 * push * push * force_weight
    pd = [2.0, 2.0, 2.0]  # P's diagonal: 2 for v_o, 2 c_j for lam_j
    ql = [-2.0 * vt[0], -2.0 * vt[1], -2.0 * vt[2]]  # q: -2 v_t, -2 c_j lam*_j
    for t in tg:
        c2 = ws / (t * t) if t != 0 else ws / (tmax * tmax)
        pd.append(c2)
        ql.append(-c2 * t)
    n, mi = tp.n, tp.mi
    buf = tp.buffer.copy()  # [P; C; q] in one array: P, C and q are contiguous views of it
    buf.ravel()[tp.flat] = pd + vals + ql
    return NominalParts(buf[:n], buf[-1], buf[n:-1], tp.bu, mi, meta, WG, tg, max(max(ql), -min(ql)), buf, tp.bl,
                        tp.sense)


class _NominalTemplate(NamedTuple):
    """What the nominal QP's arrays share for one tuple of modes: the columns, ``[P; C; q]`` with the
    constant entries of ``C`` (``-1`` on ``lam_n``, ``+-1`` on ``lam_t``), and where ``P``'s diagonal, the
    state's entries of ``C`` and ``q`` go (flat indices, in that order)."""

    meta: list[tuple[int, str]]
    n: int
    mi: int
    buffer: Array
    flat: NDArray[np.intp]
    bu: Array
    bl: Array
    sense: NDArray[np.intc]


@functools.lru_cache(maxsize=64)
def _nominal_template(modes: tuple[str, ...]) -> _NominalTemplate:
    """Rows of ``C``: per contact, ``-lam_n <= 0`` then ``-sigma v_f . v_o <= 0`` (sliding) or
    ``+-lam_t - mu lam_n <= 0`` (sticking), for every contact; then ``n' . v_o = 0`` and ``v_f . v_o = 0``
    (sticking). The state's entries are listed per contact as ``n'``, then ``-sigma v_f`` (sliding) or
    ``v_f, -mu, -mu`` (sticking), matching :func:`nominal_parts`."""
    meta = force_columns(modes)
    n = 3 + len(meta)
    mi = sum(2 if SLIDING_SENSE[mo] != 0 else 3 for mo in modes)
    me = sum(1 if SLIDING_SENSE[mo] != 0 else 2 for mo in modes)
    buffer = np.zeros((n + mi + me + 1, n))  # [P; C; q]
    C = buffer[n:-1]
    var: list[int] = []
    g_row, a_row, j = 0, mi, 0
    for mo in modes:
        C[g_row, 3 + j] = -1.0
        var += [a_row * n, a_row * n + 1, a_row * n + 2]  # n'
        if SLIDING_SENSE[mo] != 0:
            var += [(g_row + 1) * n, (g_row + 1) * n + 1, (g_row + 1) * n + 2]  # -sigma v_f
            g_row, a_row, j = g_row + 2, a_row + 1, j + 1
        else:
            var += [(a_row + 1) * n, (a_row + 1) * n + 1, (a_row + 1) * n + 2]  # v_f
            C[g_row + 1, 4 + j], C[g_row + 2, 4 + j] = 1.0, -1.0
            var += [(g_row + 1) * n + 3 + j, (g_row + 2) * n + 3 + j]  # -mu on lam_n
            g_row, a_row, j = g_row + 3, a_row + 2, j + 2
    flat = np.concatenate((np.arange(n) * (n + 1), n * n + np.array(var, dtype=np.intp),
                           (n + mi + me) * n + np.arange(n)))
    return _NominalTemplate(meta, n, mi, buffer, flat, np.zeros(mi + me), *bounds_and_sense(mi, me))


def check_presses(k: int, mode: str, n_W_d: float) -> None:
    """Raise IllPosedError when sliding contact ``k``'s reaction along its cone edge ``d = n' - sigma mu v_f``
    does not press it: ``n'^T B^-1 d <= 0`` (given as ``n_W_d``)."""
    if n_W_d <= 0:
        raise IllPosedError(f"contact {k}: sliding {mode} is ill-posed: n'^T B^-1 (n' - sigma mu v_f) <= 0, "
                            "pushing along the cone edge does not press the contact")


_SELECTORS: dict[int, Array] = {}


def _selector(n: int) -> Array:
    """``[I_3 | 0]``, shape ``(3, n)``: ``v_o = x[:3]`` (shared per size; read, never written)."""
    V = _SELECTORS.get(n)
    if V is None:
        V = _SELECTORS[n] = np.eye(3, n)
    return V


_SENSES: dict[tuple[int, int], tuple[Array, NDArray[np.intc]]] = {}


def bounds_and_sense(mi: int, me: int) -> tuple[Array, NDArray[np.intc]]:
    """The daqp lower bounds (-1e30 for ``mi`` inequality rows, 0 for ``me`` equality rows, b = 0 in every
    command QP) and
    row types, shared per shape (daqp does not write them; tests/test_qp.py)."""
    got = _SENSES.get((mi, me))
    if got is None:
        bl = np.array([-1e30] * mi + [0.0] * me)
        sense = np.array([0] * mi + [5] * me, dtype=np.intc)
        got = _SENSES[(mi, me)] = (bl, sense)
    return got


def force_columns(modes: tuple[str, ...]) -> list[tuple[int, str]]:
    """``(contact, kind)`` of every force variable of one scenario: ``"n"`` per contact, then ``"t"`` for a
    sticking one (the order of :func:`reaction_columns`)."""
    return [(k, kind) for k, mo in enumerate(modes) for kind in (("n", "t") if SLIDING_SENSE[mo] == 0 else ("n",))]


def reaction_columns_t(state: ContactState, modes: tuple[str, ...]) -> tuple[list[tuple[float, float, float]],
                                                                           list[tuple[int, str]]]:
    """:func:`reaction_columns` as plain-float 3-tuples."""
    cols: list[tuple[float, float, float]] = []
    meta: list[tuple[int, str]] = []
    for k, (geo, mo) in enumerate(zip(state.contacts, modes, strict=True)):
        g = geo.scalars
        sig = SLIDING_SENSE[mo]
        npr, vf = g.n_prime, g.v_f
        if sig == 0:
            cols += [npr, vf]
            meta += [(k, "n"), (k, "t")]
        else:
            s = -sig * g.mu
            cols.append((npr[0] + s * vf[0], npr[1] + s * vf[1], npr[2] + s * vf[2]))
            meta.append((k, "n"))
    return cols, meta


def solver_options(name: str) -> dict[str, Any]:
    """Backend options for an exact answer: OSQP gets tight tolerances and polishing."""
    if name == "osqp":
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 200000, "verbose": False}
    return {}


def solve_qp(qp: CommandQP, solver: str | None = None, *, tol: float = 1e-6) -> tuple[Array | None, SolverInfo]:
    """Solve ``qp`` and check the answer against its KKT conditions.

    The default backend, daqp, is called directly on the stacked form ``[G; A] x`` (inequalities,
    then equalities, as qpsolvers stacks them); every other backend goes through
    ``qpsolvers.solve_problem``. The direct call saves qpsolvers' per-call checks (about 10 us,
    a third of a nominal command's budget) and keeps daqp's exit flag, so that a cycling or
    iteration-limited solve is reported as such instead of as an infeasible QP.

    Returns ``(x, info)``; ``x`` is ``None`` when the backend reports the QP infeasible.

    Raises
    ------
    SolverError
        Unknown or uninstalled backend, a backend failure other than infeasibility, or a solution
        whose residuals exceed ``tol`` (scaled).
    """
    name = DEFAULT_SOLVER if solver is None else solver
    t0 = time.perf_counter()
    if name == "daqp":
        C, bu, bl, sense = qp.stacked
        asc = np.ascontiguousarray  # daqp reads the buffers as C-ordered (a strided view would be misread)
        x, lam, iters = solve_daqp(asc(qp.P), asc(qp.q), C, bu, bl, sense, qp)
    else:
        x, lam, iters = _solve_qpsolvers(qp, name)
    dt = time.perf_counter() - t0
    if x is None:
        return None, SolverInfo(name, "infeasible", float("nan"), float("nan"), float("nan"), dt, iters)
    return x, checked(name, kkt_residuals(qp, x, lam), qp.scale, x.tolist(), dt, iters, tol, qp)


def checked(name: str, res: tuple[float, float, float], scale: float, xl: list[float], dt: float,
            iters: int | None, tol: float, problem: Any) -> SolverInfo:
    """The SolverInfo of an optimal solve whose KKT residuals ``res = (primal, dual, gap)`` pass ``tol``,
    relative to ``max(1, scale, |x|_inf)`` (``xl``: the solution as a list); a SolverError (with
    ``problem`` attached) if they do not."""
    pr, dr, gap = res
    sc = max(1.0, scale, max(xl), -min(xl))
    if not (pr <= tol * sc and dr <= tol * sc * 10 and abs(gap) <= tol * sc * sc * 10):
        raise SolverError(name, f"inaccurate solution: primal residual {pr:.3g}, dual residual {dr:.3g}, "
                          f"duality gap {gap:.3g} (tolerance {tol:g} x {sc:.3g})", problem)
    return SolverInfo(name, "optimal", pr, dr, gap, dt, iters)


#: daqp's exit flags below zero (daqp's ``api.h``); -1 (infeasible) is an answer, the others are failures.
_DAQP_FAILURES = {-2: "the active-set method cycled", -3: "the QP is unbounded below",
                  -4: "the iteration limit was reached", -5: "the Hessian is not positive definite",
                  -6: "the equality constraints over-determine the problem", -7: "the time limit was reached",
                  -8: "the problem type is not supported"}


def solve_daqp(H: Array, f: Array, C: Array, bu: Array, bl: Array, sense: NDArray[np.intc],
               problem: Any = None) -> tuple[Array | None, Array | None, int | None]:
    """``min 1/2 x'Hx + f'x`` s.t. ``bl <= C x <= bu`` (rows typed by ``sense``) with daqp, on C-ordered
    arrays. Returns ``(x, lam, iterations)``, ``(None, None, iterations)`` if infeasible.

    Raises SolverError for any other daqp failure (exit flags in ``_DAQP_FAILURES``) or exception.
    """
    import daqp

    try:
        x, _, flag, out = daqp.solve(H, f, C, bu, bl, sense)
    except Exception as exc:  # backend errors become synth's own
        raise SolverError("daqp", f"raised {type(exc).__name__}: {exc}", problem) from exc
    if flag > 0:
        return x, out["lam"], out["iterations"]
    if flag == -1:
        return None, None, out["iterations"]
    raise SolverError("daqp", f"exit flag {flag}: {_DAQP_FAILURES.get(flag, 'unknown failure')}", problem)


def _solve_qpsolvers(qp: CommandQP, name: str) -> tuple[Array | None, Array | None, int | None]:
    import qpsolvers

    if name not in qpsolvers.available_solvers:
        raise SolverError(name, f"not available; installed QP backends: {', '.join(qpsolvers.available_solvers)} "
                          f"(install another with pip, e.g. `pip install qpsolvers[{name}]`)")
    P, G, A = qp.P, qp.G, qp.A
    if name in qpsolvers.sparse_solvers and name not in qpsolvers.dense_solvers:
        from scipy import sparse

        P, G, A = sparse.csc_matrix(P), sparse.csc_matrix(G), sparse.csc_matrix(A)
    prob = qpsolvers.Problem(P, qp.q, G if qp.G.size else None, qp.h if qp.G.size else None,
                             A if qp.A.size else None, qp.b if qp.A.size else None)
    try:
        with warnings.catch_warnings():
            # backends' own deprecation notices are not the user's concern, and their status warnings
            # ("OSQP exited with status 'primal infeasible'") are reported through the returned status
            warnings.simplefilter("ignore", DeprecationWarning)
            warnings.simplefilter("ignore", PendingDeprecationWarning)
            warnings.filterwarnings("ignore", message=".*exited with status", category=UserWarning)
            sol = qpsolvers.solve_problem(prob, solver=name, **solver_options(name))
    except Exception as exc:  # backend errors become synth's own
        raise SolverError(name, f"raised {type(exc).__name__}: {exc}", qp) from exc
    if not sol.found or sol.x is None:
        return None, None, None
    if sol.z is None and sol.y is None:
        return np.asarray(sol.x, dtype=float), None, None
    mi, me = qp.G.shape[0], qp.A.shape[0]
    lam = np.concatenate((np.zeros(mi) if sol.z is None else sol.z, np.zeros(me) if sol.y is None else sol.y))
    return np.asarray(sol.x, dtype=float), lam, None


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
    r = ra.tolist()  # reductions on lists: cheaper than numpy's for the few rows of a command QP
    req = r[mi:]
    pr = max(0.0, max(r[:mi], default=0.0), max(req, default=0.0), -min(req, default=0.0))
    if lam is None:
        return pr, 0.0, 0.0
    g = P @ x + lam @ C + q if PCq is None else np.concatenate((x, lam, _ONE)) @ PCq
    gl = g.tolist()
    return pr, max(max(gl), -min(gl)), sum(map(operator.mul, x.tolist(), gl)) - sum(map(operator.mul, r, lam.tolist()))


_ONE = np.ones(1)
