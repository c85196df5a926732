r"""Distance from a point to a finitely generated cone in :math:`R^3`, exactly, by Caratheodory.

For generators :math:`g_1 .. g_m` (the columns of ``G``, shape ``(3, m)``) and a target ``t``, the non-negative
least-squares residual

.. math:: r(G, t) = \min_{x \ge 0} |G x - t|

is the distance from ``t`` to the cone ``K = {G x : x >= 0}``. Its minimizer ``p* = G x*`` (the projection of ``t``
onto the closed convex ``K``) is, by Caratheodory's theorem, a positive combination ``G_S y`` of a linearly
independent subset ``S`` of at most three generators; the optimality conditions give ``g_i . (p* - t) = 0`` for
``i`` in ``S``, so ``p*`` is the orthogonal projection of ``t`` onto the span of ``G_S``: the unconstrained least
squares on ``S``, whose coefficients are then ``y >= 0``. Every subset whose least-squares coefficients are
non-negative gives a point of ``K``, no closer than ``p*``. Hence

.. math:: r(G, t) = \min\big(|t|,\ \min_{S,\ |S| \le 3,\ y_S \ge 0} |G_S y_S - t|\big),

an enumeration of at most :math:`\binom{m}{1} + \binom{m}{2} + \binom{m}{3}` tiny least-squares problems (14 for
the four cone edges of two contacts), on the generators scaled to unit length (the same cone), each by a QR
factorization (the residual as the distance to the span, stable however large the coefficients). It is what
:func:`scipy.optimize.nnls` computes, without importing :mod:`scipy.optimize` (0.5 to 2 s per process, paid by
every sweep worker at its first jam check).
"""

from __future__ import annotations

import itertools

import numpy as np

from synth._types import Array
from synth.errors import InputError

__all__ = ["cone_distance"]

#: A unit generator closer than this to the span of the others of a subset is taken as dependent on them (the
#: subset without it spans the same space and is enumerated too).
INDEPENDENT = 1e-13


def cone_distance(G: Array, t: Array) -> float:
    """The distance ``min_{x >= 0} |G x - t|`` from ``t`` (shape ``(3,)``) to the cone of the columns of ``G``
    (shape ``(3, m)``, ``m >= 0``), in the units of ``t`` (see module)."""
    G = np.asarray(G, dtype=float)
    t = np.asarray(t, dtype=float)
    if G.ndim != 2 or G.shape[0] != 3 or t.shape != (3,):
        raise InputError(f"cone_distance needs generators of shape (3, m) and a target of shape (3,), got "
                         f"{G.shape} and {t.shape}")
    if not (np.all(np.isfinite(G)) and np.all(np.isfinite(t))):
        raise InputError("cone_distance needs finite generators and target")
    best = float(np.linalg.norm(t))
    a = np.max(np.abs(G), axis=0)  # shape (m,), empty for no generators
    G = G[:, a > 0.0] / a[a > 0.0]  # the same cone from unit generators (scaled twice: no underflow of |g|^2)
    G = G / np.linalg.norm(G, axis=0)
    m = G.shape[1]
    for k in range(1, min(3, m) + 1):
        for S in itertools.combinations(range(m), k):
            Q, R = np.linalg.qr(G[:, S])
            d = np.abs(np.diag(R))
            if d.min() <= INDEPENDENT:
                continue  # dependent columns: a smaller subset spans the same space
            y = np.linalg.solve(R, Q.T @ t)
            if np.all(y >= 0.0):
                r = float(np.linalg.norm(t - Q @ (Q.T @ t)))  # |t - projection onto span G_S|, stable
                if r < best:
                    best = r
    return best
