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
    cols: list[Array] = []
    meta: list[tuple[int, str]] = []
    for k, (g, m) in enumerate(zip(state.contacts, modes, strict=True)):
        sig = sliding_sense(m)
        if sig == 0:
            cols += [g.n_prime, g.v_f]
            meta += [(k, "n"), (k, "t")]
        else:
            cols.append(g.n_prime - sig * g.mu * g.v_f)
            meta.append((k, "n"))
    return np.array(cols).T.reshape(3, -1), meta


def force_targets(state: ContactState, modes: tuple[str, ...], push: float,
                  beta: tuple[float, ...]) -> Array:
    """Target forces ``lam*`` (one per column of :func:`reaction_columns`).

    The target reaction is ``g* = s * unit(sum_k beta_k d_hat_k)`` with ``d_k`` the sliding cone
    edge (or ``n'_k`` when sticking) and ``s`` such that ``|B^{-1} g*| = push``; its split over the
    contacts is ``lam*_k = s beta_k / (|d_k| |sum_j beta_j d_hat_j|)``; tangential forces of
    sticking contacts get target 0.
    """
    W = np.linalg.inv(state.damping)
    ds = []
    for g, m in zip(state.contacts, modes, strict=True):
        sig = sliding_sense(m)
        ds.append(g.n_prime - sig * g.mu * g.v_f)
    dn = [float(np.linalg.norm(d)) for d in ds]
    w = sum(beta[k] * ds[k] / dn[k] for k in range(len(ds)))
    nw = float(np.linalg.norm(w))
    s = push / float(np.linalg.norm(W @ (w / nw)))
    out = []
    for k, m in enumerate(modes):
        lam = s * beta[k] / (dn[k] * nw)
        out.append(lam)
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
    f_min = np.zeros(K) if f_min is None else f_min
    s_min = np.zeros(K) if s_min is None else s_min
    S = len(states)
    weights = np.ones(S) if weights is None else weights
    W = np.linalg.inv(states[0].damping)
    blocks = []
    columns: list[Column] = []
    n = 3
    for s, st in enumerate(states):
        Gs, meta = reaction_columns(st, modes)
        blocks.append((n, Gs, meta))
        for j, (k, kind) in enumerate(meta):
            columns.append(Column(s, k, kind, n + j))
        n += Gs.shape[1]
    P = np.zeros((n, n))
    q = np.zeros(n)
    A_rows: list[Array] = []
    G_rows: list[Array] = []
    h_vals: list[float] = []
    Vmaps = []
    tscale = np.where(np.abs(targets) > 0, np.abs(targets), max(float(np.max(np.abs(targets))), 1e-300))
    for s, (st, (start, Gs, meta)) in enumerate(zip(states, blocks, strict=True)):
        m = Gs.shape[1]
        V = np.zeros((3, n))
        V[:, :3] = np.eye(3)
        V[:, start:start + m] = W @ Gs
        Vmaps.append(V)
        P += 2.0 * weights[s] * V.T @ V
        q += -2.0 * weights[s] * V.T @ v_t
        c = force_weight * push * push / (tscale * tscale)
        idx = np.arange(start, start + m)
        P[idx, idx] += 2.0 * weights[s] * c
        q[idx] += -2.0 * weights[s] * c * targets
        for j, (k, kind) in enumerate(meta):
            g = st.contacts[k]
            col = start + j
            if kind == "n":
                A_rows.append(g.n_prime @ V)
                row = np.zeros(n)
                row[col] = -1.0
                G_rows.append(row)
                h_vals.append(-float(f_min[k]))
                sig = sliding_sense(modes[k])
                if sig != 0:
                    G_rows.append(-sig * (g.v_f @ V))
                    h_vals.append(-float(s_min[k]))
            else:
                A_rows.append(g.v_f @ V)
                for sgn in (1.0, -1.0):
                    row = np.zeros(n)
                    row[col] = sgn
                    row[col - 1] = -g.mu
                    G_rows.append(row)
                    h_vals.append(0.0)
    P = 0.5 * (P + P.T)
    return CommandQP(P, q, np.array(G_rows).reshape(-1, n), np.array(h_vals), np.array(A_rows).reshape(-1, n),
                     np.zeros(len(A_rows)), columns, Vmaps, targets)


def solver_options(name: str) -> dict[str, Any]:
    """Backend options for an exact answer: OSQP gets tight tolerances and polishing."""
    if name == "osqp":
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 200000, "verbose": False}
    return {}


def solve_qp(qp: CommandQP, solver: str | None = None, *, tol: float = 1e-7) -> tuple[Array | None, SolverInfo]:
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
    scale = max(1.0, float(np.max(np.abs(qp.q))), float(np.max(np.abs(sol.x))))
    pr = float(sol.primal_residual())
    dr = float(sol.dual_residual()) if sol.y is not None or sol.z is not None else 0.0
    gap = float(sol.duality_gap()) if sol.y is not None or sol.z is not None else 0.0
    info = SolverInfo(name, "optimal", pr, dr, gap, dt)
    if not (pr <= tol * scale and dr <= tol * scale * 10 and abs(gap) <= tol * scale * scale * 10):
        raise SolverError(name, f"inaccurate solution: primal residual {pr:.3g}, dual residual {dr:.3g}, "
                          f"duality gap {gap:.3g} (tolerance {tol:g} x {scale:.3g})", qp, sol)
    return np.asarray(sol.x, dtype=float), info
