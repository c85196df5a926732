r"""Ranges of affine functions over a small polyhedron, by exact vertex and ray enumeration.

The forward model (:mod:`synth.forward`) meets small polyhedra
``P = {y in R^d : c0 + Cn y >= 0}`` (``d <= 8`` free parameters, a few dozen rows): the contact
forces of a statically indeterminate state, or a family of velocities. It needs, for affine
objectives ``f_j(y) = obj0_j + objd_j . y``, the range ``[min_P f_j, max_P f_j]`` and a point of
``P``. This module computes them without an iterative LP solver, from the Minkowski-Weyl
decomposition ``P = L + conv(V) + cone(R)``:

1. *Constant rows* (``|Cn_i| ~ 0``) are tested once (``c0_i >= -eps``); the others are
   normalized to unit length.
2. *Lineality space* ``L = null(Cn)``: from the SVD ``Cn = U S W^T``, the directions with a
   singular value at or below ``RANK_RTOL S_max`` span ``L``; an objective with a component along
   ``L`` is unbounded both ways. The rest lives in ``y = Z w``, ``w in R^r``, where ``A = Cn Z``
   has full column rank and ``P' = {w : c0 + A w >= 0}`` is pointed.
3. *Vertices* ``V``: every ``r``-subset ``I`` of (unit) rows with ``|det A_I|`` above the volume
   floor (:func:`_volume_floor`) gives ``w = -A_I^{-1} c0_I``, a vertex when ``c0 + A w >= -eps``.
   ``P`` is empty exactly when there is none (a non-empty pointed polyhedron has a vertex).
4. *Extreme rays* ``R`` of the recession cone ``{w : A w >= 0}``: every ``(r-1)``-subset of rows
   spanning a volume above the floor gives a line ``t u``; ``+u`` or ``-u`` is a ray when
   ``A (+-u) >= -RAY_ATOL``.

The floor is ``SUBSET_RTOL`` scaled down by the product of the largest singular values of ``A``, so
it is consistent with the rank test of step 2: by Cauchy-Binet the largest ``k``-subset volume is at
least ``S_1 ... S_k / sqrt(C(m, k))``, above the floor, so a rank the SVD accepts always has subsets
to build on. (An absolute floor dropped every subset of rows such as (1, 0, 0), (1, 1e-8, 0),
(1, 0, 1e-8), whose singular values each pass the rank test while their product is 1e-16, and
reported their non-empty cone empty.)

Then ``max_P f_j = +inf`` if ``objd_j`` has a component along ``L`` or ``objd_j Z . u > 0`` for a
ray ``u``, else ``max_V f_j`` (a linear function bounded above on a pointed polyhedron attains
its maximum at a vertex); the same for the minimum. The point returned is the centroid of the
distinct vertices (rays are not followed): for ``d = 1`` the midpoint of a bounded interval or
its finite end, the rule of the one-parameter case of :func:`synth.forward._polytope`.

The work is ``C(m, r)`` small LU solves and ``r C(m, r - 1)`` small determinants, batched: for
the forward model's polyhedra (``m <= 18``, ``r <= 5``) a few thousand at most, about a
millisecond. Tolerances are relative to the problem's scale: in normalized rows,
row by row, ``eps_i = FEAS_RTOL max(1, |c0_i|, sum_j |A_ij w_j|)``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from synth._types import Array
from synth.errors import InputError

__all__ = ["PolyhedronRanges", "polyhedron_ranges"]

#: Rows with ``|Cn_i|_2 <= ZERO_RTOL max(1, max_i |Cn_i|_2)`` are constant (do not depend on ``y``).
ZERO_RTOL = 1e-13
#: Singular values of the normalized ``Cn`` below ``RANK_RTOL S_max`` span the lineality space.
RANK_RTOL = 1e-10
#: An ``r``-subset of unit rows defines a vertex (or ``r - 1`` rows a ray) only if the volume they
#: span (``|det|``, at most 1) exceeds this, scaled down by the rows' own volume (:func:`_volume_floor`).
SUBSET_RTOL = 1e-11
#: Feasibility of a vertex: ``c0_i + A_i w >= -FEAS_RTOL max(1, |c0_i|, sum_j |A_ij w_j|)`` (unit rows, each judged
#: by the size of its own terms).
FEAS_RTOL = 1e-10
#: A unit direction ``u`` is a recession direction when ``A u >= -RAY_ATOL`` (unit rows).
RAY_ATOL = 1e-11
#: An objective grows along a unit ray ``u`` (or the lineality space) when ``e . u > OBJ_RTOL |e|``.
OBJ_RTOL = 1e-10
#: Objectives with ``max |objd_j| <= OBJ_ATOL`` are constant (their range is ``obj0_j``).
OBJ_ATOL = 1e-13


@dataclass(frozen=True)
class PolyhedronRanges:
    """Ranges of affine objectives over a non-empty polyhedron.

    Attributes
    ----------
    lo, hi : array (p,)
        ``min`` and ``max`` of each objective (``-inf`` / ``inf`` for an unbounded end).
    point : array (d,)
        A point of the polyhedron (the centroid of its distinct vertices).
    vertices : array (n_v, d)
        The distinct vertices of the pointed part, in ``y`` (plus the lineality space's origin).
    rays : array (n_r, d)
        Unit extreme rays of the recession cone's pointed part, in ``y``; computed only when there is an objective
        (``p >= 1``: they decide unbounded maxima), empty (shape ``(0, d)``) otherwise.
    lineality : array (d, d - r)
        Orthonormal basis of the lineality space (the lines contained in the polyhedron).
    """

    lo: Array
    hi: Array
    point: Array
    vertices: Array
    rays: Array
    lineality: Array


@cache
def _subsets(m: int, r: int) -> NDArray[np.intp]:
    """Every ``r``-subset of ``range(m)`` as rows of an index array ``(C(m, r), r)``."""
    out = np.array(list(itertools.combinations(range(m), r)), dtype=np.intp).reshape(math.comb(m, r), r)
    out.setflags(write=False)
    return out


def _vertices(A: Array, b: Array, S: Array | None = None) -> Array:
    """Distinct vertices of the pointed ``{w : b + A w >= 0}`` (``A`` (m, r) unit rows, rank r; ``S``: lower
    bounds of its singular values for :func:`_volume_floor`, its own when not given)."""
    m, r = A.shape
    idx = _subsets(m, r)
    As = A[idx]  # (n, r, r), unit rows: |det| <= 1, small only when the rows are nearly dependent
    keep = np.abs(np.linalg.det(As)) > _volume_floor(_singular(A) if S is None else S, m, r)
    if not np.any(keep):
        return np.zeros((0, r))
    W = np.linalg.solve(As[keep], -b[idx[keep]][:, :, None])[:, :, 0]
    # each row judged by the size of its own terms, max(1, |b_i|, sum_j |A_ij w_j|): one nearly constant row
    # (|Cn_i| ~ 1e-11, so |b_i| ~ 1e11) must not widen the others' tolerance, nor a vertex far along a direction
    # a row does not see
    scale = np.maximum(np.maximum(1.0, np.abs(b))[None, :], np.abs(W) @ np.abs(A).T)  # (n, m)
    W = W[np.all(b[None, :] + W @ A.T >= -FEAS_RTOL * scale, axis=1)]
    return _distinct(W, FEAS_RTOL * np.maximum(1.0, np.max(np.abs(W), axis=1, initial=0.0)))


def _singular(A: Array) -> Array:
    """The singular values of ``A``, largest first."""
    return np.asarray(np.linalg.svd(A, compute_uv=False), dtype=float)


def _volume_floor(S: Array, m: int, k: int) -> float:
    """The volume a ``k``-subset of ``m`` unit rows with singular values ``S`` must exceed to be used.

    ``SUBSET_RTOL min(1, S_1 ... S_k / sqrt(C(m, k)))``. By
    Cauchy-Binet the squared volumes of the ``k``-subsets sum to the ``k``-th elementary symmetric
    function of ``S^2``, at least ``(S_1 ... S_k)^2``; so the largest volume exceeds the floor and a
    rank the SVD accepted always has a subset to build on (an absolute floor would drop every
    subset of rank-3 rows whose singular values are each well above ``RANK_RTOL``, their product not).
    Lower bounds of the singular values give a lower floor, still below the largest volume.
    """
    return SUBSET_RTOL * min(1.0, float(np.prod(S[:k])) / math.sqrt(math.comb(m, k)))


def _rays(A: Array, S: Array | None = None) -> Array:
    """Unit extreme rays of the pointed cone ``{w : A w >= 0}`` (``A`` (m, r) unit rows, rank r; ``S`` as for
    :func:`_vertices`).

    An extreme ray spans the null space of ``r - 1`` independent rows: for the rows ``A_J``, the
    generalized cross product ``u_i = (-1)^i det(A_J without column i)`` (``|u|`` is the volume
    spanned by ``A_J``, at most 1).
    """
    m, r = A.shape
    if r == 1:
        cand = np.array([[1.0], [-1.0]])
    else:
        AJ = A[_subsets(m, r - 1)]  # (n, r-1, r)
        cols = np.arange(r)
        u = np.stack([(-1.0) ** i * np.linalg.det(AJ[:, :, cols != i]) for i in range(r)], axis=1)
        nu = np.linalg.norm(u, axis=1)
        big = nu > _volume_floor(_singular(A) if S is None else S, m, r - 1)
        u = u[big] / nu[big, None]
        cand = np.concatenate([u, -u])
    R = cand[np.all(cand @ A.T >= -RAY_ATOL, axis=1)]
    return _distinct(R, np.full(R.shape[0], 1e3 * RAY_ATOL))


def _distinct(X: Array, tol: Array) -> Array:
    """The rows of ``X`` without the repeats (a row within ``tol`` (max norm) of an earlier one)."""
    if X.shape[0] <= 1:
        return X
    dist = np.max(np.abs(X[:, None, :] - X[None, :, :]), axis=2)
    return X[~np.any(np.tril(dist <= tol[:, None], k=-1), axis=1)]


def polyhedron_ranges(c0: Array, Cn: Array, obj0: Array, objd: Array) -> PolyhedronRanges | None:
    r"""Ranges of ``obj0 + objd @ y`` over ``P = {y : c0 + Cn @ y >= 0}``, or ``None`` when ``P`` is empty.

    Parameters
    ----------
    c0 : array (m,)
        Constant part of the ``m`` constraints (any units; each row is tested relative to its scale).
    Cn : array (m, d)
        Their linear part in the ``d`` free parameters.
    obj0 : array (p,)
        Constant part of the ``p`` affine objectives.
    objd : array (p, d)
        Their linear part.

    Returns
    -------
    PolyhedronRanges or None
        ``lo``, ``hi`` (p,) with ``-inf`` / ``inf`` for unbounded ends, a point of ``P`` and the
        decomposition ``P = lineality + conv(vertices) + cone(rays)``; ``None`` when ``P`` is
        empty (within the feasibility tolerance, see the module docstring).

    Raises
    ------
    InputError
        When ``c0`` or ``Cn`` has a non-finite entry (an infinite constant would pass or fail every test).
    """
    c0 = np.asarray(c0, dtype=float)
    Cn = np.asarray(Cn, dtype=float)
    obj0 = np.asarray(obj0, dtype=float)
    objd = np.asarray(objd, dtype=float)
    if not (np.all(np.isfinite(c0)) and np.all(np.isfinite(Cn))):
        raise InputError("polyhedron_ranges: the constraints c0 + Cn y >= 0 must be finite")
    m, d = Cn.shape
    p = obj0.shape[0]
    rn = np.linalg.norm(Cn, axis=1)
    const = rn <= ZERO_RTOL * max(1.0, float(np.max(rn, initial=0.0)))
    cc = c0[const]
    if np.any(cc < -FEAS_RTOL * np.maximum(1.0, np.abs(cc))):
        return None
    A = Cn[~const] / rn[~const, None]
    b = c0[~const] / rn[~const]
    if A.shape[0]:
        _, S, Wt = np.linalg.svd(A)
        r = int(np.sum(S > RANK_RTOL * S[0]))
    else:
        Wt, r = np.eye(d), 0
    Z, Lin = Wt[:r].T, Wt[r:].T  # (d, r), (d, d - r)
    if r == 0:
        Vw, Rw = np.zeros((1, 0)), np.zeros((0, 0))
    else:
        Ar = A @ Z
        an = np.linalg.norm(Ar, axis=1)  # 1 up to the dropped singular values
        Ar /= an[:, None]
        br = b / an
        # S[:r] are the singular values of A Z; dividing its rows by an <= 1 only grows every subset's volume, so
        # they are lower bounds for Ar's volume floor
        Vw = _vertices(Ar, br, S[:r])
        if Vw.shape[0] == 0:
            return None
        Rw = _rays(Ar, S[:r]) if p else np.zeros((0, r))
    V = Vw @ Z.T  # (n_v, d)
    R = Rw @ Z.T  # (n_r, d)
    lo, hi = obj0.copy(), obj0.copy()
    for j in range(p):
        e = objd[j]
        ne = float(np.max(np.abs(e), initial=0.0))
        if ne <= OBJ_ATOL:
            continue
        en = float(np.linalg.norm(e))
        if Lin.shape[1] and float(np.max(np.abs(e @ Lin))) > OBJ_RTOL * en:
            lo[j], hi[j] = -math.inf, math.inf
            continue
        vals = V @ e
        er = R @ e
        hi[j] = math.inf if np.any(er > OBJ_RTOL * en) else obj0[j] + float(np.max(vals))
        lo[j] = -math.inf if np.any(er < -OBJ_RTOL * en) else obj0[j] + float(np.min(vals))
    V.setflags(write=False)
    R.setflags(write=False)
    return PolyhedronRanges(lo, hi, V.mean(axis=0), V, R, Lin)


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
