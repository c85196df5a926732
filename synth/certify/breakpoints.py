r"""Where the forward model's answer can change as the friction coefficient varies: exact breakpoints in ``mu``.

For a fixed contact state and command ``v_c``, set every contact's friction coefficient to the same
``mu``. In each mode assignment (separate / stick / slide+ / slide- per contact) the forward model solves
the square system ``M(mu) z = -R v_c`` with ``M = R B^-1 C(mu)``: ``R`` stacks the velocity constraints
(``n'_k`` of every touching contact, ``v_f_k`` of every sticking one) and ``C(mu)`` the force columns
(``n'_k`` and ``v_f_k`` when sticking, ``n'_k - sigma_k mu v_f_k`` when sliding with sense ``sigma_k``),
so every entry of ``M`` is affine in ``mu``. By Cramer's rule ``z = N(mu) / det M(mu)`` with polynomial
``N`` of degree at most ``m - 1`` and ``det M`` of degree at most ``m`` (the number of force variables),
and every sign test of the assignment - ``lam_n >= 0``, ``mu lam_n -+ lam_t >= 0``, ``n'_k . v_o >= 0``
for a separating contact and ``sigma_k v_f_k . v_o > 0`` for a sliding one, with
``v_o = v_c + B^-1 C(mu) z`` - is the sign of ``P(mu) / det M(mu)`` for a polynomial ``P`` of degree at
most ``m``. The set of solutions, and so
whether the outcome is unique and in the desired modes, can only change at a real root of one of these
polynomials or of ``det M``.

Assignments with more force variables than velocity constraints can bind (two sticking contacts:
``v_o = 0``, the forces a one-parameter family) have ``det M = 0`` for every ``mu``; such a jammed solution
exists iff ``-B v_c`` lies in the combined friction cone of the contacts, whose boundary is crossed
where ``det[g_i(mu), g_j(mu), B v_c] = 0`` for two cone generators ``g = n'_k -+ mu v_f_k``: degree 2.

:func:`mu_breakpoints` returns every such root in ``[0, mu_max]``. The polynomials are recovered exactly
(up to round-off) by evaluating them at Chebyshev points and interpolating; spurious roots of a
polynomial that vanishes identically only add breakpoints, which costs one more forward-model call
where the caller checks each piece, never a wrong answer.

All this assumes that every assignment with one to three force variables has a regular system
``M(mu)`` except at isolated ``mu`` (the roots of ``det M``, which are breakpoints). Where one is
singular for every ``mu`` - for two contacts, ``(stick, slide)`` when the sliding contact's normal
line passes through the sticking contact's point (a box in a corner with its wall contact at floor
level; two contacts pinching the part on one line of action), or ``(slide, slide)`` when the two
normals are one line - the forward model solves it by its singular rules (null spaces, families of
velocities or forces), and its solution set can change at values of ``mu`` that are roots of none of
these polynomials (seen in random pinched states: families gaining or losing members).
:func:`breakpoints_complete` tells whether the assumption holds, with a margin over the forward
model's own singularity test; the caller must not treat the breakpoints as complete where it does not.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.polynomial import chebyshev as cheb

from synth._types import Array
from synth.geometry.state import ContactState

SEP, STICK, SLIDE_POS, SLIDE_NEG = 0, 1, 2, 3


def _roots_in(values: Array, nodes: Array, lo: float, hi: float, degree: int) -> list[float]:
    """Real roots in ``[lo, hi]`` of the polynomial of degree ``<= degree`` through ``(nodes, values)``
    (``nodes`` in the interval mapped to ``[-1, 1]``); none when it vanishes at every node."""
    scale = float(np.max(np.abs(values)))
    if scale == 0.0 or not np.isfinite(scale):
        return []
    c = cheb.chebfit(nodes, values / scale, degree)
    # trailing coefficients at round-off level would give huge spurious roots: drop them
    while c.size > 1 and abs(c[-1]) <= 1e-13 * float(np.max(np.abs(c))):
        c = c[:-1]
    if c.size <= 1:
        return []
    out = []
    for r in cheb.chebroots(c):
        if abs(r.imag) <= 1e-7 * max(1.0, abs(r.real)) and -1.0 - 1e-9 <= r.real <= 1.0 + 1e-9:
            out.append(lo + (hi - lo) * (min(max(float(r.real), -1.0), 1.0) + 1.0) / 2.0)
    return out


def mu_breakpoints(state: ContactState, v_c: Array, mu_max: float) -> list[float]:
    """Every ``mu`` in ``[0, mu_max]`` at which the forward model's solution set for command ``v_c`` can change,
    when all contacts share the friction coefficient ``mu`` (see the module docstring).

    Parameters
    ----------
    state : ContactState
        The contacts (their own ``mu`` is ignored) and the damping ``B``.
    v_c : array (3,)
        Commanded velocity [length/s].
    mu_max : float
        Upper end of the searched range.

    Returns
    -------
    list of float
        Sorted, with duplicates (within ``1e-12 max(1, mu_max)``) merged.
    """
    K = len(state.contacts)
    W = state.W
    v_c = np.asarray(v_c, dtype=float)
    vs = v_c / max(float(np.max(np.abs(v_c))), 1e-300)
    N = [np.array(g.scalars.n_prime) for g in state.contacts]
    F = [np.array(g.scalars.v_f) for g in state.contacts]
    lo, hi = 0.0, float(mu_max)
    deg = 4  # >= the degree of every polynomial below (m <= 3 force variables; the cone facets: 2)
    nodes = np.cos(np.pi * (np.arange(2 * deg + 1) + 0.5) / (2 * deg + 1))  # Chebyshev points of [-1, 1]
    mus = lo + (hi - lo) * (nodes + 1.0) / 2.0
    out: list[float] = []
    for codes in itertools.product(range(4), repeat=K):
        m_vars = sum(2 if c == STICK else 1 if c != SEP else 0 for c in codes)
        if m_vars == 0 or m_vars > 3:
            continue  # nothing to solve, or always singular (the cone facets below)
        R = np.array([N[k] for k in range(K) if codes[k] != SEP] + [F[k] for k in range(K) if codes[k] == STICK])
        vals: list[list[float]] = []
        for mu in mus:
            cols = []
            for k, c in enumerate(codes):
                if c == STICK:
                    cols += [N[k], F[k]]
                elif c == SLIDE_POS:
                    cols.append(N[k] - mu * F[k])
                elif c == SLIDE_NEG:
                    cols.append(N[k] + mu * F[k])
            WC = W @ np.array(cols).T
            M = R @ WC
            d = float(np.linalg.det(M))
            adj_b = _adjugate(M) @ (-(R @ vs))  # det M * z
            v_det = vs * d + WC @ adj_b  # det M * v_o
            row = [d]
            j = 0
            for k, c in enumerate(codes):
                if c == SEP:
                    row.append(float(N[k] @ v_det))  # the normal speed
                    continue
                ln = float(adj_b[j])
                row.append(ln)  # lam_n
                if c == STICK:
                    lt = float(adj_b[j + 1])
                    row += [mu * ln - lt, mu * ln + lt]  # the friction cone
                    j += 2
                else:
                    row.append(float(F[k] @ v_det))  # the sliding speed
                    j += 1
            vals.append(row)
        V = np.array(vals)
        for col in range(V.shape[1]):
            out += _roots_in(V[:, col], nodes, lo, hi, deg)
    # jammed solutions (every touching contact sticking, v_o = 0): -B v_c on a facet of the combined cone
    if K >= 2:
        Bv = state.damping @ vs
        gens = [(k, s) for k in range(K) for s in (1.0, -1.0)]
        for (ka, sa), (kb, sb) in itertools.combinations(gens, 2):
            vals1 = [float(np.linalg.det(np.array([N[ka] + sa * mu * F[ka], N[kb] + sb * mu * F[kb], Bv])))
                     for mu in mus]
            out += _roots_in(np.array(vals1), nodes, lo, hi, deg)
    out = sorted(x for x in out if lo <= x <= hi)
    merged: list[float] = []
    for x in out:
        if not merged or x - merged[-1] > 1e-12 * max(1.0, hi):
            merged.append(x)
    return merged


#: An assignment's system counts as singular for every ``mu`` when its smallest singular value, in the forward
#: model's normalization (unit rows ``n'_k``, ``v_f_k`` and unit force columns, ``Wh = (B / max diag B)^-1``), stays
#: below this multiple of ``|Wh|_1`` at every interpolation node. The forward model takes its singular path below
#: ``tol |Wh|_1`` (``tol = 1e-9`` by default): 1e-6 leaves three orders of magnitude between the two.
SINGULAR_SIGMA = 1e-6

#: Where :func:`breakpoints_complete` evaluates the systems, as fractions of ``mu_max``: the 9 Chebyshev points of
#: :func:`mu_breakpoints` mapped to ``[0, 1]``. ``det M`` has degree <= 3 in ``mu``, so it vanishes at all of them
#: only if it vanishes identically.
_UNIT_NODES = (np.cos(np.pi * (np.arange(9) + 0.5) / 9) + 1.0) / 2.0


def breakpoints_complete(state: ContactState, mu_max: float) -> bool:
    """Whether :func:`mu_breakpoints` is complete for ``state`` on ``[0, mu_max]``: every mode assignment with one
    to three force variables has a regular system somewhere in the range (module docstring). False when one is
    singular at every interpolation node (smallest singular value below :data:`SINGULAR_SIGMA` in the forward
    model's normalization); then the solution set can change between breakpoints."""
    K = len(state.contacts)
    B = np.asarray(state.damping, dtype=float)
    Wh = np.linalg.inv(B / float(np.max(np.diag(B))))
    w = float(np.max(np.abs(Wh).sum(axis=0)))
    N = [np.array(g.scalars.n_prime) for g in state.contacts]
    F = [np.array(g.scalars.v_f) for g in state.contacts]
    Nu = [n / np.linalg.norm(n) for n in N]
    Fu = [f / np.linalg.norm(f) for f in F]
    mus = float(mu_max) * _UNIT_NODES
    for codes in itertools.product(range(4), repeat=K):
        m_vars = sum(2 if c == STICK else 1 if c != SEP else 0 for c in codes)
        if m_vars == 0 or m_vars > 3:
            continue
        R = np.array([Nu[k] for k in range(K) if codes[k] != SEP] + [Fu[k] for k in range(K) if codes[k] == STICK])
        cols = []  # each (nodes, 3): the unit force columns at every node
        for k, c in enumerate(codes):
            if c == STICK:
                cols += [np.broadcast_to(Nu[k], (mus.size, 3)), np.broadcast_to(Fu[k], (mus.size, 3))]
            elif c != SEP:
                sigma = 1.0 if c == SLIDE_POS else -1.0
                col = N[k] - sigma * mus[:, None] * F[k]
                cols.append(col / np.linalg.norm(col, axis=1)[:, None])
        M = (R @ Wh) @ np.stack(cols, axis=2)  # (nodes, m, m)
        if float(np.max(np.linalg.svd(M, compute_uv=False)[:, -1])) < SINGULAR_SIGMA * w:
            return False
    return True


def _adjugate(M: Array) -> Array:
    """``adj(M)``, so that ``adj(M) b = det(M) M^-1 b`` also where ``M`` is singular (cofactors, ``m <= 3``)."""
    m = M.shape[0]
    if m == 1:
        return np.ones((1, 1))
    A = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            minor = np.delete(np.delete(M, i, axis=0), j, axis=1)
            A[j, i] = (-1) ** (i + j) * float(np.linalg.det(minor))
    return A
