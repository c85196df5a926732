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

import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import vec3
from .command import SolverInfo, sliding_sense
from .errors import SolverError
from .state import ContactState

Array = NDArray[np.float64]

#: Default backend: dense, active-set, exact.
DEFAULT_SOLVER = "daqp"


@dataclass(frozen=True)
class Column:
    """One force variable: scenario ``s``, contact ``k``, ``kind`` ``"n"`` or ``"t"``."""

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

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.P.shape[0])


def reaction_columns(state: ContactState, modes: tuple[str, ...]) -> tuple[Array, list[tuple[int, str]]]:
    """Force directions of the desired modes, shape ``(3, m)``, and their ``(contact, kind)``.

    Sliding contact ``k`` with sense ``sigma``: one column ``n'_k - sigma mu_k v_f_k``.
    Sticking contact: columns ``n'_k`` and ``v_f_k``.
    """
    cols, meta = _reaction_cols(state, modes)
    return np.array(cols).T, meta


def force_targets(state: ContactState, modes: tuple[str, ...], push: float,
                  beta: tuple[float, ...]) -> Array:
    """Target forces ``lam*`` (one per column of :func:`reaction_columns`).

    The target reaction is ``g* = s * unit(sum_k beta_k d_hat_k)`` with ``d_k`` the sliding cone
    edge (or ``n'_k`` when sticking) and ``s`` such that ``|B^{-1} g*| = push``; its split over the
    contacts is ``lam*_k = s beta_k / (|d_k| |sum_j beta_j d_hat_j|)``; tangential forces of
    sticking contacts get target 0.
    """
    ds = []
    for geo, m in zip(state.contacts, modes, strict=True):
        g = geo.scalars
        s = -sliding_sense(m) * g.mu
        npr, vf = g.n_prime, g.v_f
        ds.append((npr[0] + s * vf[0], npr[1] + s * vf[1], npr[2] + s * vf[2]))
    dn = [vec3.norm(d) for d in ds]
    w = (0.0, 0.0, 0.0)
    for k, d in enumerate(ds):
        w = vec3.axpy(beta[k] / dn[k], d, w)
    nw = vec3.norm(w)
    Wm = state.W.tolist()
    Ww = (vec3.dot(Wm[0], w), vec3.dot(Wm[1], w), vec3.dot(Wm[2], w))
    s = push * nw / vec3.norm(Ww)
    out = []
    for k, m in enumerate(modes):
        out.append(s * beta[k] / (dn[k] * nw))
        if sliding_sense(m) == 0:
            out.append(0.0)
    return np.array(out)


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
    f_min = np.zeros(K) if f_min is None else np.asarray(f_min, dtype=float)
    s_min = np.zeros(K) if s_min is None else np.asarray(s_min, dtype=float)
    S = len(states)
    weights = np.ones(S) if weights is None else weights
    sig = [sliding_sense(m) for m in modes]
    kinds: list[tuple[int, str]] = []
    for k, sg in enumerate(sig):
        kinds.append((k, "n"))
        if sg == 0:
            kinds.append((k, "t"))
    m = len(kinds)
    n = 3 + S * m
    W = states[0].W
    tscale = np.where(np.abs(targets) > 0, np.abs(targets), max(float(np.max(np.abs(targets))), 1e-300))
    cdiag = force_weight * push * push / (tscale * tscale)
    n_idx = [j for j, (_, kind) in enumerate(kinds) if kind == "n"]
    t_idx = [j for j, (_, kind) in enumerate(kinds) if kind == "t"]
    slide = [k for k in range(K) if sig[k] != 0]
    stick = [k for k in range(K) if sig[k] == 0]
    P = np.zeros((n, n))
    q = np.zeros(n)
    A_blocks, G_blocks, h_blocks, Vmaps = [], [], [], []
    columns: list[Column] = []
    for s, st in enumerate(states):
        start = 3 + s * m
        Gs, _ = reaction_columns(st, modes)
        V = np.zeros((3, n))
        V[:, :3] = np.eye(3)
        V[:, start:start + m] = W @ Gs
        Vmaps.append(V)
        wgt = weights[s]
        P += (2.0 * wgt) * (V.T @ V)
        q -= (2.0 * wgt) * (V.T @ v_t)
        sl = slice(start, start + m)
        P[sl, sl] += np.diag((2.0 * wgt) * cdiag)
        q[sl] -= (2.0 * wgt) * cdiag * targets
        Nk = np.array([g.scalars.n_prime for g in st.contacts])
        Fk = np.array([g.scalars.v_f for g in st.contacts])
        rows = [Nk @ V]
        if stick:
            rows.append(Fk[stick] @ V)
        A_blocks.append(np.vstack(rows))
        Gn = np.zeros((K, n))
        Gn[np.arange(K), [start + j for j in n_idx]] = -1.0
        G_blocks.append(Gn)
        h_blocks.append(-f_min)
        if slide:
            G_blocks.append(-(np.array([sig[k] for k in slide])[:, None] * (Fk[slide] @ V)))
            h_blocks.append(-s_min[slide])
        if stick:
            mus = np.array([st.contacts[k].scalars.mu for k in stick])
            for sgn in (1.0, -1.0):
                Gt = np.zeros((len(stick), n))
                rows_i = np.arange(len(stick))
                Gt[rows_i, [start + t_idx[i] for i in range(len(stick))]] = sgn
                Gt[rows_i, [start + t_idx[i] - 1 for i in range(len(stick))]] = -mus
                G_blocks.append(Gt)
                h_blocks.append(np.zeros(len(stick)))
        columns += [Column(s, k, kind, start + j) for j, (k, kind) in enumerate(kinds)]
    A = np.vstack(A_blocks)
    return CommandQP(0.5 * (P + P.T), q, np.vstack(G_blocks), np.concatenate(h_blocks), A, np.zeros(A.shape[0]),
                     columns, Vmaps, targets)


def build_nominal_qp(state: ContactState, modes: tuple[str, ...], v_t: Array, targets: Array, *, push: float,
                     force_weight: float = 0.1) -> CommandQP:
    """The single-scenario QP of :func:`build_command_qp` (no margins), built with plain floats.

    Same matrices as ``build_command_qp([state], ...)`` (tested), at control rate: the nominal
    command path calls this once per step.
    """
    Wm = state.W.tolist()
    cols, meta = _reaction_cols(state, modes)
    m = len(cols)
    n = 3 + m
    # V = [I | W G]: v_o = V x
    WG = [tuple(Wm[i][0] * c[0] + Wm[i][1] * c[1] + Wm[i][2] * c[2] for i in range(3)) for c in cols]
    Vcols: list[tuple[float, ...]] = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)] + WG
    vt = (float(v_t[0]), float(v_t[1]), float(v_t[2]))
    tg = [float(t) for t in targets]
    tmax = max(abs(t) for t in tg)
    P = [[0.0] * n for _ in range(n)]
    q = [0.0] * n
    for i in range(n):
        a = Vcols[i]
        q[i] = -2.0 * (a[0] * vt[0] + a[1] * vt[1] + a[2] * vt[2])
        for j in range(i, n):
            b = Vcols[j]
            P[i][j] = P[j][i] = 2.0 * (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
    for j in range(m):
        ts = abs(tg[j]) if tg[j] != 0 else tmax
        c = force_weight * push * push / (ts * ts)
        P[3 + j][3 + j] += 2.0 * c
        q[3 + j] -= 2.0 * c * tg[j]
    A_rows: list[list[float]] = []
    G_rows: list[list[float]] = []
    h: list[float] = []
    for j, (k, kind) in enumerate(meta):
        g = state.contacts[k].scalars
        if kind == "n":
            a = g.n_prime
            A_rows.append([a[0] * v[0] + a[1] * v[1] + a[2] * v[2] for v in Vcols])
            row = [0.0] * n
            row[3 + j] = -1.0
            G_rows.append(row)
            h.append(0.0)
            sig = sliding_sense(modes[k])
            if sig != 0:
                f = g.v_f
                G_rows.append([-sig * (f[0] * v[0] + f[1] * v[1] + f[2] * v[2]) for v in Vcols])
                h.append(0.0)
        else:
            f = g.v_f
            A_rows.append([f[0] * v[0] + f[1] * v[1] + f[2] * v[2] for v in Vcols])
            for sgn in (1.0, -1.0):
                row = [0.0] * n
                row[3 + j] = sgn
                row[3 + j - 1] = -g.mu
                G_rows.append(row)
                h.append(0.0)
    columns = [Column(0, k, kind, 3 + j) for j, (k, kind) in enumerate(meta)]
    V = np.array(Vcols).T
    return CommandQP(np.array(P), np.array(q), np.array(G_rows), np.array(h), np.array(A_rows),
                     np.zeros(len(A_rows)), columns, [V], targets)


def _reaction_cols(state: ContactState, modes: tuple[str, ...]) -> tuple[list[tuple[float, float, float]],
                                                                        list[tuple[int, str]]]:
    cols: list[tuple[float, float, float]] = []
    meta: list[tuple[int, str]] = []
    for k, (geo, mo) in enumerate(zip(state.contacts, modes, strict=True)):
        g = geo.scalars
        sig = sliding_sense(mo)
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
    """Solve ``qp`` with a qpsolvers backend and check the answer.

    Returns ``(x, info)``; ``x`` is ``None`` when the backend reports the QP infeasible.

    Raises
    ------
    SolverError
        Unknown or uninstalled backend, or a solution whose residuals exceed ``tol`` (scaled).
    """
    import qpsolvers

    name = DEFAULT_SOLVER if solver is None else solver
    if name not in qpsolvers.available_solvers:
        raise SolverError(name, f"not available; installed QP backends: {', '.join(qpsolvers.available_solvers)} "
                          f"(install another with pip, e.g. `pip install qpsolvers[{name}]`)")
    P, G, A = qp.P, qp.G, qp.A
    if name in qpsolvers.sparse_solvers and name not in qpsolvers.dense_solvers:
        from scipy import sparse

        P, G, A = sparse.csc_matrix(P), sparse.csc_matrix(G), sparse.csc_matrix(A)
    prob = qpsolvers.Problem(P, qp.q, G if qp.G.size else None, qp.h if qp.G.size else None,
                             A if qp.A.size else None, qp.b if qp.A.size else None)
    t0 = time.perf_counter()
    try:
        if name == "daqp":
            sol = qpsolvers.solve_problem(prob, solver=name)
        else:
            with warnings.catch_warnings():
                # backends' own deprecation notices are not the user's concern
                warnings.simplefilter("ignore", DeprecationWarning)
                warnings.simplefilter("ignore", PendingDeprecationWarning)
                sol = qpsolvers.solve_problem(prob, solver=name, **solver_options(name))
    except Exception as exc:  # backend errors become synth's own
        raise SolverError(name, f"raised {type(exc).__name__}: {exc}", qp) from exc
    dt = time.perf_counter() - t0
    if not sol.found or sol.x is None:
        info = SolverInfo(name, "infeasible", float("nan"), float("nan"), float("nan"), dt)
        return None, info
    x = np.asarray(sol.x, dtype=float)
    pr, dr, gap = kkt_residuals(qp, x, sol.z, sol.y)
    scale = max(1.0, float(abs(qp.q).max()), float(abs(x).max()), float(abs(qp.h).max()) if qp.h.size else 0.0)
    info = SolverInfo(name, "optimal", pr, dr, gap, dt)
    if not (pr <= tol * scale and dr <= tol * scale * 10 and abs(gap) <= tol * scale * scale * 10):
        raise SolverError(name, f"inaccurate solution: primal residual {pr:.3g}, dual residual {dr:.3g}, "
                          f"duality gap {gap:.3g} (tolerance {tol:g} x {scale:.3g})", qp, sol)
    return x, info


def kkt_residuals(qp: CommandQP, x: Array, z: Array | None, y: Array | None) -> tuple[float, float, float]:
    """Primal residual ``max(Gx - h, |Ax - b|)``, dual residual ``|Px + q + G'z + A'y|_inf`` and duality
    gap ``x'Px + q'x + h'z + b'y`` (0 for an exact KKT point)."""
    Px = qp.P @ x
    pr = 0.0
    grad = Px + qp.q
    gap = float(x @ Px + qp.q @ x)
    if qp.G.size:
        pr = max(pr, float((qp.G @ x - qp.h).max()))
        if z is not None:
            grad = grad + qp.G.T @ z
            gap += float(qp.h @ z)
    if qp.A.size:
        pr = max(pr, float(abs(qp.A @ x - qp.b).max()))
        if y is not None:
            grad = grad + qp.A.T @ y
            gap += float(qp.b @ y)
    dr = float(abs(grad).max()) if (z is not None or y is not None) else 0.0
    return max(pr, 0.0), dr, gap if (z is not None or y is not None) else 0.0
