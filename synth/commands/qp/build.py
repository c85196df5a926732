r"""The command QP, built as data (matrices you can inspect): :func:`build_command_qp` over scenarios.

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

The single-scenario QP at control rate is in :mod:`synth.commands.qp.nominal`; solving and checking any of
them is :mod:`synth.commands.qp.backends` (with the check of :mod:`synth.commands.qp.kkt`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from synth._types import Array
from synth.commands.result import PRESS_TOL
from synth.errors import IllPosedError
from synth.geometry import vec3
from synth.geometry.desired import SLIDING_SENSE
from synth.geometry.state import ContactState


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
    cols, meta = reaction_columns_floats(state, modes)
    return np.array(cols).T, meta


def force_targets(state: ContactState, modes: tuple[str, ...], push: float,
                  beta: tuple[float, ...]) -> Array:
    """Target forces ``lam*`` (one per column of :func:`reaction_columns`).

    The target reaction is ``g* = s * unit(sum_k beta_k d_hat_k)`` with ``d_k`` the sliding cone
    edge (or ``n'_k`` when sticking) and ``s`` such that ``|B^{-1} g*| = push``; its split over the
    contacts is ``lam*_k = s beta_k / (|d_k| |sum_j beta_j d_hat_j|)``; tangential forces of
    sticking contacts get target 0.
    """
    cols, meta = reaction_columns_floats(state, modes)
    ds = [c for c, (_, kind) in zip(cols, meta, strict=True) if kind == "n"]  # the normal columns are the d_k
    return np.array(target_split(ds, [vec3.norm(d) for d in ds], state.W_rows, push, beta, meta))


def target_split(ds: list[tuple[float, float, float]], dn: list[float], W_rows: tuple[tuple[float, float, float], ...],
                 push: float, beta: tuple[float, ...], meta: list[tuple[int, str]]) -> list[float]:
    """``lam*`` per force column (``meta``) from the contacts' cone edges ``ds`` (norms ``dn``): the split of
    ``g* = s * unit(sum_k beta_k d_k / |d_k|)`` with ``|B^-1 g*| = push`` (``W_rows``: ``B^-1``)."""
    w0 = w1 = w2 = 0.0
    for k, d in enumerate(ds):
        a = beta[k] / dn[k]
        w0 += a * d[0]
        w1 += a * d[1]
        w2 += a * d[2]
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    (W00, W01, W02), (W10, W11, W12), (W20, W21, W22) = W_rows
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




def check_presses(k: int, mode: str, n_W_d: float, scale: float = 1.0) -> None:
    """Raise IllPosedError when one sliding contact ``k``'s reaction along its cone edge ``d = n' - sigma mu v_f``
    does not press it: ``n'^T B^-1 d <= PRESS_TOL |n'| |B^-1 d|`` (``n_W_d``, ``scale = |n'| |B^-1 d|``).

    For one contact this is exact: with ``v_c = v_t - B^-1 d lam`` (``lam >= 0``) the normal speed of the
    free motion is ``n' . v_c = -lam n'^T B^-1 d >= 0``, so separating is a solution beside the desired
    sliding one whatever the force: the outcome is never unique.
    """
    if n_W_d <= PRESS_TOL * scale:
        raise IllPosedError(f"contact {k}: sliding {mode} is ill-posed: n'^T B^-1 (n' - sigma mu v_f) = {n_W_d:.3g} "
                            "<= 0, pushing along the cone edge does not press the contact (separating is always "
                            "a solution too)")


def check_pair_presses(contacts: Any, ds: list[tuple[float, float, float]],
                       Wds: list[tuple[float, float, float]]) -> None:
    """Raise IllPosedError when two sliding contacts can never both be pressed.

    The pair's mode matrix is ``M_ij = n'_i^T B^-1 d_j`` (``d_j`` contact ``j``'s sliding cone edge,
    ``Wds[j] = B^-1 d_j``). A command ``v_c = v_t - B^-1 (lam_1 d_1 + lam_2 d_2)``, ``lam >= 0``, has free
    normal speeds ``n'_i . v_c = -(M lam)_i``; when every entry of ``M`` is ``<= 0`` both are ``>= 0`` for
    every split, so separating from both contacts is always a solution too and no command gives a unique
    outcome. Otherwise (even when one contact alone would not be pressed, ``M_kk <= 0``) some split can
    be unique and the forward model judges the command (no a priori refusal).
    """
    M = [[vec3.dot(contacts[i].scalars.n_prime, Wds[j]) for j in range(2)] for i in range(2)]
    scale = max(vec3.norm(contacts[i].scalars.n_prime) * vec3.norm(Wds[j]) for i in range(2) for j in range(2))
    if all(M[i][j] <= PRESS_TOL * scale for i in range(2) for j in range(2)):
        raise IllPosedError(
            "the two sliding contacts are ill-posed as a pair: every entry of M_ij = n'_i^T B^-1 d_j is <= 0 "
            f"({[[round(x, 6) for x in r] for r in M]}), so no split of the contact forces presses either "
            "contact (separating from both is always a solution too)")


_SENSES: dict[tuple[int, int], tuple[Array, NDArray[np.intc]]] = {}


def bounds_and_sense(mi: int, me: int) -> tuple[Array, NDArray[np.intc]]:
    """The daqp lower bounds (-1e30 for ``mi`` inequality rows, 0 for ``me`` equality rows, as b = 0 in every
    command QP) and row types, shared per shape (daqp does not write them; tests/test_qp.py)."""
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


def reaction_columns_floats(state: ContactState, modes: tuple[str, ...]) -> tuple[list[tuple[float, float, float]],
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


