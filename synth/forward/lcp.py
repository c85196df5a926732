r"""An independent second forward model for cross-checking :mod:`synth.forward`: the Stewart–Trinkle LCP.

Each contact's friction force is split into two non-negative parts along the two friction
directions, ``lam_t = b_plus - b_minus``, and a slack ``gamma`` (the sliding speed magnitude) is
added. With ``x = (lam_n, b_plus, b_minus, gamma)`` (each ``(K,)``, all ``>= 0``) and

.. math::

    v_o = v_c + B^{-1} (N \lambda_n + F (b^+ - b^-)),

the complementarity conditions ``0 <= x  _|_  w >= 0`` with

==================  ===============================
``lam_n``           ``w_n = n' . v_o``
``b_plus``          ``w_+ = gamma + v_f . v_o``
``b_minus``         ``w_- = gamma - v_f . v_o``
``gamma``           ``w_g = mu lam_n - b_plus - b_minus``
==================  ===============================

are exactly Coulomb's law at a velocity-level contact (no convex relaxation): ``w = M x + q`` is
linear, and every solution is found by enumerating the ``2**(4K)`` complementary index sets
(``x_i = 0`` or ``w_i = 0`` for each ``i``); each leaves a square linear system. Singular systems
(e.g. both ``b_plus`` and ``b_minus`` basic, or statically indeterminate contacts) are solved by
least squares and, when the least-squares point violates a sign, by an LP feasibility problem
(HiGHS) over the index set's polyhedron, which returns one of its points.

This module shares no code with :mod:`synth.forward` beyond the contact state. It is meant for
tests (``K <= 3``; ``4096`` index sets for three contacts).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError
from synth.geometry.state import ContactState

#: Largest number of contacts accepted (``2**(4K)`` index sets).
MAX_CONTACTS = 3


def lcp_matrices(state: ContactState, v_c: Array) -> tuple[Array, Array, Array]:
    """The LCP data ``(M, q, W)`` with ``w = M x + q``, ``x = (lam_n, b_plus, b_minus, gamma)``.

    Parameters
    ----------
    state : ContactState
        The contacts and the damping.
    v_c : array (3,)
        Commanded velocity [length/s].

    Returns
    -------
    M : array (4K, 4K)
    q : array (4K,)
    W : array (3, 3)
        ``B^-1``.
    """
    K = len(state.contacts)
    N = np.asarray(state.N, dtype=float).reshape(3, K)
    F = np.asarray(state.F, dtype=float).reshape(3, K)
    mu = np.asarray(state.mu, dtype=float).reshape(K)
    W = np.linalg.inv(np.asarray(state.damping, dtype=float))
    J = np.vstack([N.T, F.T])  # (2K, 3): normal and tangential velocity rows
    G = np.hstack([N, F, -F])  # (3, 3K): generalized forces of lam_n, b_plus, b_minus
    JWG = J @ W @ G  # (2K, 3K)
    Z, E = np.zeros((K, K)), np.eye(K)
    M = np.block([
        [JWG[:K], Z],
        [JWG[K:], E],
        [-JWG[K:], E],
        [np.diag(mu), -E, -E, Z],
    ])
    q = np.concatenate([N.T @ v_c, F.T @ v_c, -(F.T @ v_c), np.zeros(K)])
    return M, q, W


def solve_all(state: ContactState, v_c: Any, *, tol: float = 1e-9) -> list[tuple[Array, Array, Array]]:
    """Every solution of the Stewart–Trinkle LCP, by enumeration of complementary index sets.

    Parameters
    ----------
    state : ContactState
        At most three contacts.
    v_c : array_like (3,)
        Commanded velocity [length/s].
    tol : float
        Relative tolerance of the sign tests (the problem is scaled to ``|v_c| = 1`` and
        ``max(diag B) = 1``).

    Returns
    -------
    list of (v_o, lam_n, lam_t)
        ``v_o`` (3,) [length/s], ``lam_n`` and ``lam_t = b_plus - b_minus`` (K,) [force];
        duplicates (same velocity and forces) removed. For statically indeterminate forces only
        some members of the force family appear (vertices of index-set polyhedra).
    """
    v = np.asarray(v_c, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"v_c must be three finite numbers, got {v_c!r}")
    K = len(state.contacts)
    if K > MAX_CONTACTS:
        raise InputError(f"the LCP enumeration handles at most {MAX_CONTACTS} contacts, got {K}")
    B = np.asarray(state.damping, dtype=float)
    s = float(np.linalg.norm(v)) or 1.0
    beta = float(np.max(np.diag(B)))
    N = np.asarray(state.N, dtype=float).reshape(3, K)
    F = np.asarray(state.F, dtype=float).reshape(3, K)
    if K == 0:
        return [(v.copy(), np.zeros(0), np.zeros(0))]
    from dataclasses import replace

    scaled = replace(state, damping=B / beta)
    M, q, W = lcp_matrices(scaled, v / s)
    n = 4 * K
    bits = (np.arange(2**n)[:, None] >> np.arange(n)[None, :]) & 1
    basic = bits.astype(bool)  # w_i = 0 (x_i free) where True, x_i = 0 where False
    eye = np.eye(n)
    A = np.where(basic[:, :, None], M[None, :, :], eye[None, :, :])
    rhs = np.where(basic, -q[None, :], 0.0)
    det = np.linalg.det(A)
    reg = np.flatnonzero(np.abs(det) > 1e-300)
    xs = np.full((A.shape[0], n), np.nan)
    regular = np.zeros(A.shape[0], dtype=bool)
    if reg.size:
        inv = np.linalg.inv(A[reg])
        cond = np.abs(A[reg]).sum(axis=1).max(axis=1) * np.abs(inv).sum(axis=1).max(axis=1)
        good = cond < 1e10
        xs[reg[good]] = np.einsum("mij,mj->mi", inv[good], rhs[reg[good]])
        regular[reg[good]] = True

    found: list[Array] = []

    def feasible(x: Array, t: float) -> bool:
        w = M @ x + q
        sc = max(1.0, float(np.max(np.abs(x))))
        return bool(np.all(x >= -t * sc) and np.all(w >= -t * sc))

    for i in np.flatnonzero(regular):
        if feasible(xs[i], tol):
            found.append(xs[i])
    K3 = 3 * K
    Gx = np.zeros((3, n))  # v_o = v_c + Gx @ x
    Gx[:, :K3] = W @ np.hstack([N, F, -F])
    vh = v / s
    seen_v = [vh + Gx @ x for x in found]
    for i in np.flatnonzero(~regular):
        U, S, Vt = np.linalg.svd(A[i])
        r = int(np.sum(S > 1e-12 * S[0]))
        x = Vt[:r].T @ ((U[:, :r].T @ rhs[i]) / S[:r])
        if float(np.linalg.norm(A[i] @ x - rhs[i])) > 1e-9 * max(1.0, float(np.linalg.norm(rhs[i]))):
            continue
        if feasible(x, tol):
            found.append(x)
            seen_v.append(vh + Gx @ x)
            continue
        # Only look for a feasible point when it may bring a new velocity.
        if float(np.max(np.abs(Gx @ Vt[r:].T), initial=0.0)) <= 1e-12:
            v0 = vh + Gx @ x
            if any(float(np.max(np.abs(v0 - w))) <= 1e-7 * max(1.0, float(np.max(np.abs(v0)))) for w in seen_v):
                continue
        xl = _family_point(x, Vt[r:].T, M, q, tol) if n - r == 1 else _lp_point(A[i], rhs[i], M, q)
        if xl is not None and feasible(xl, 1e-7):
            found.append(xl)
            seen_v.append(vh + Gx @ xl)

    out: list[tuple[Array, Array, Array]] = []
    keys: list[Array] = []
    for x in found:
        ln, bp, bm = x[:K], x[K:2 * K], x[2 * K:3 * K]
        lt = bp - bm
        vo = v / s + W @ (N @ ln + F @ lt)
        key = np.concatenate([vo, ln, lt])
        sc = max(1.0, float(np.max(np.abs(key))))
        if any(float(np.max(np.abs(key - k))) <= 1e-7 * sc for k in keys):
            continue
        keys.append(key)
        out.append((vo * s, ln * beta * s, lt * beta * s))
    return out


def _family_point(x0: Array, nv: Array, M: Array, q: Array, tol: float) -> Array | None:
    """A point of ``{x0 + y nv : x >= 0, M x + q >= 0}`` (one parameter ``y``) or ``None``."""
    a = np.concatenate([x0, M @ x0 + q])
    b = np.concatenate([nv[:, 0], M @ nv[:, 0]])
    t = tol * max(1.0, float(np.max(np.abs(x0))))
    zero = np.abs(b) <= 1e-13
    if np.any(a[zero] < -t):
        return None
    pos, neg = b > 1e-13, b < -1e-13
    lo = float(np.max((-t - a[pos]) / b[pos], initial=-np.inf))
    hi = float(np.min((-t - a[neg]) / b[neg], initial=np.inf))
    if lo > hi:
        return None
    y = lo if np.isfinite(lo) else hi if np.isfinite(hi) else 0.0
    return np.asarray(x0 + y * nv[:, 0], dtype=float)


def _lp_point(A: Array, rhs: Array, M: Array, q: Array) -> Array | None:
    """A point of ``{x >= 0 : A x = rhs, M x + q >= 0}`` or ``None`` (HiGHS)."""
    from scipy.optimize import linprog

    n = A.shape[1]
    res = linprog(np.zeros(n), A_ub=-M, b_ub=q, A_eq=A, b_eq=rhs, bounds=[(0, None)] * n, method="highs")
    if res.status != 0:
        return None
    return np.asarray(res.x, dtype=float)
