"""Overlap of polygons: the depth of points inside a polygon and the penetration test between two placed polygons
(vertices inside the other, or edges crossing its interior), vectorized over vertices and edges."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from synth._types import Array


def point_depth(poly: Array, p: Array) -> float:
    """Signed depth of ``p`` in the polygon with vertices ``poly`` (shape (n, 2), CCW).

    Positive inside (distance to the boundary), negative outside [length].
    """
    n = poly.shape[0]
    inside = False
    best = math.inf
    for k in range(n):
        a, b = poly[k], poly[(k + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            xint = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if xint > p[0]:
                inside = not inside
        d = b - a
        t = min(1.0, max(0.0, float((p - a) @ d) / float(d @ d)))
        best = min(best, float(np.linalg.norm(a + t * d - p)))
    return best if inside else -best


def points_depth(poly: Array, pts: Array, edges: tuple[Array, Array, Array] | None = None) -> Array:
    """Signed depth of every point of ``pts`` (shape (k, 2)) in the CCW polygon ``poly`` (shape (n, 2)):
    distance to the boundary, positive inside and negative outside, shape (k,) [length].

    ``edges`` may pass the polygon's precomputed ``(a, b, d)`` (edge starts, ends, directions).
    """
    e = depth_arrays(*(_edge_arrays(poly) if edges is None else edges))
    dist = _boundary_distance(e, pts)
    return np.where(_inside(e, pts), dist, -dist)


def depth_arrays(a: Array, b: Array, d: Array) -> DepthArrays:
    """What the depth tests need of a polygon with edges ``a -> b = a + d``: ``(a_x, a_y, b_y, dx/dy, a, d,
    1/|d|^2)``, with ``dx/dy`` set to 0 on horizontal edges (which no horizontal ray crosses)."""
    dy = d[:, 1]
    flat = dy == 0
    inv_slope = np.where(flat, 0.0, d[:, 0] / np.where(flat, 1.0, dy))
    return a[:, 0], a[:, 1], b[:, 1], inv_slope, a, d, 1.0 / (d[:, 0] * d[:, 0] + dy * dy)


def deepest_inside(arrays: DepthArrays, pts: Array) -> float:
    """Largest depth of the points ``pts`` (shape (k, 2)) strictly inside the polygon with depth arrays
    ``arrays`` (:attr:`Polygon.depth_arrays`), 0 when none is inside [length]: ``max(0, points_depth)``,
    with distances computed only for the inside points."""
    inside = _inside(arrays, pts)
    if not inside.any():
        return 0.0
    return float(_boundary_distance(arrays, pts[inside]).max())


def _edge_arrays(poly: Array) -> tuple[Array, Array, Array]:
    b = np.roll(poly, -1, axis=0)
    return poly, b, b - poly


def _inside(arrays: DepthArrays, pts: Array) -> NDArray[np.bool_]:
    """Even-odd crossing test of every point (a ray toward +x), shape (k,)."""
    ax, ay, by, inv_slope = arrays[:4]
    px, py = pts[:, 0:1], pts[:, 1:2]
    crosses = (ay > py) != (by > py)
    xint = ax + (py - ay) * inv_slope
    return (crosses & (xint > px)).sum(axis=1) % 2 == 1


def _boundary_distance(arrays: DepthArrays, pts: Array) -> Array:
    """Distance of every point to the polygon's boundary, shape (k,)."""
    a, d, inv_l2 = arrays[4:]
    rel = pts[:, None, :] - a[None, :, :]
    t = np.minimum(np.maximum(np.einsum("pek,ek->pe", rel, d) * inv_l2, 0.0), 1.0)
    diff = rel - t[..., None] * d
    return np.asarray(np.sqrt(np.einsum("pek,pek->pe", diff, diff).min(axis=1)))


def penetration(p: Array, q: Array, tol: float) -> str | None:
    """Describe how polygons ``p`` and ``q`` (vertex arrays, CCW) overlap by more than ``tol``.

    Touching (a vertex on an edge, collinear edges) is not overlap. Returns ``None`` when the
    interiors are disjoint up to ``tol``. Only the edges and vertices of each polygon inside the other's
    bounding box (grown by ``tol``) can take part in an overlap; they alone are tested, vectorized.
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    ep, eq = _edges_near(p, q, tol), _edges_near(q, p, tol)
    pa, pb, qa, qb = p[ep], np.roll(p, -1, axis=0)[ep], q[eq], np.roll(q, -1, axis=0)[eq]
    # pairs of candidate edges whose bounding boxes (grown by tol) overlap, in lexicographic order
    ii, jj = np.nonzero((np.minimum(pa, pb)[:, None, :] <= np.maximum(qa, qb)[None, :, :] + tol).all(axis=2)
                        & (np.maximum(pa, pb)[:, None, :] >= np.minimum(qa, qb)[None, :, :] - tol).all(axis=2))
    a, b, c, d = pa[ii], pb[ii], qa[jj], qb[jj]
    o1, o2, o3, o4 = _orients(a, b, c), _orients(a, b, d), _orients(c, d, a), _orients(c, d, b)
    cross = (((o1 > tol) & (o2 < -tol)) | ((o1 < -tol) & (o2 > tol))) & (
        ((o3 > tol) & (o4 < -tol)) | ((o3 < -tol) & (o4 > tol)))
    if cross.any():
        k = int(np.argmax(cross))
        return f"edge {ep[ii[k]]} of the first crosses edge {eq[jj[k]]} of the second"
    for first, other, (u, w) in (("first", "second", (p, q)), ("second", "first", (q, p))):
        cand = _vertices_near(u, w, tol)
        if cand.size:
            deep = points_depth(w, u[cand]) > tol
            if deep.any():
                return f"vertex {cand[int(np.argmax(deep))]} of the {first} lies inside the {other}"
    # Without proper crossings or vertices inside, the boundaries meet only where a vertex of one
    # lies on an edge of the other. Split every edge at those vertices: if the interiors overlap,
    # some piece runs through the other's interior, or the interiors coincide (then two collinear
    # edges overlap with the same direction, both interiors on their left).
    for first, other, (u, w, eu) in (("first", "second", (p, q, ep)), ("second", "first", (q, p, eq))):
        inside = _edge_inside(u, w, tol, eu)
        if inside is not None:
            return f"edge {inside} of the {first} passes through the interior of the {other}"
    ab, cd = b - a, d - c
    same = ((ab * cd).sum(axis=1) > 0) & (np.abs(o1) <= tol) & (np.abs(o2) <= tol)
    for k in np.flatnonzero(same).tolist():
        if _collinear_overlap(a[k], b[k], c[k], d[k]) > tol:
            return (f"edge {ep[ii[k]]} of the first and edge {eq[jj[k]]} of the second overlap with the interiors "
                    "on the same side")
    return None


def _edges_near(u: Array, w: Array, tol: float) -> NDArray[np.intp]:
    """Indices of the edges of polygon ``u`` whose bounding boxes meet the bounding box of ``w`` grown by ``tol``."""
    a, b = u, np.roll(u, -1, axis=0)
    lo, hi = w.min(axis=0) - tol, w.max(axis=0) + tol
    return np.flatnonzero(((np.minimum(a, b) <= hi) & (np.maximum(a, b) >= lo)).all(axis=1))


def _vertices_near(u: Array, w: Array, tol: float) -> NDArray[np.intp]:
    """Indices of the vertices of ``u`` inside the bounding box of ``w`` grown by ``tol``."""
    lo, hi = w.min(axis=0) - tol, w.max(axis=0) + tol
    return np.flatnonzero(((u >= lo) & (u <= hi)).all(axis=1))


def _orients(a: Array, b: Array, c: Array) -> Array:
    """:func:`_orient` row by row: signed distances of the points ``c`` from the lines ``a b``, shape ``(k,)``."""
    d = b - a
    e = c - a
    return (d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]) / np.hypot(d[:, 0], d[:, 1])


def _edge_inside(p: Array, q: Array, tol: float, edges: NDArray[np.intp] | None = None) -> int | None:
    """First edge of ``p`` (among ``edges``, default all) with a piece (between the vertices of ``q`` lying on it)
    inside ``q``."""
    n = p.shape[0]
    idx = np.arange(n) if edges is None else edges
    if idx.size == 0:
        return None
    a = p[idx]
    d = np.roll(p, -1, axis=0)[idx] - a
    L2 = (d * d).sum(axis=1)
    L = np.sqrt(L2)
    wi = _vertices_near(q, p, tol)
    w = q[wi]
    rel = w[None, :, :] - a[:, None, :]  # (edges, vertices, 2)
    t = (rel * d[:, None, :]).sum(axis=2) / L2[:, None]
    off = (d[:, None, 0] * rel[:, :, 1] - d[:, None, 1] * rel[:, :, 0]) / L[:, None]
    on = (t >= -tol / L[:, None]) & (t <= 1 + tol / L[:, None]) & (np.abs(off) <= tol)
    mids, owner = [], []
    for r in range(idx.size):
        ts = sorted([0.0, 1.0] + np.clip(t[r][on[r]], 0.0, 1.0).tolist())
        for t0, t1 in zip(ts[:-1], ts[1:], strict=True):
            if (t1 - t0) * L[r] > tol:
                mids.append(a[r] + 0.5 * (t0 + t1) * d[r])
                owner.append(r)
    if not mids:
        return None
    deep = points_depth(q, np.array(mids)) > tol
    return int(idx[owner[int(np.argmax(deep))]]) if deep.any() else None


def _collinear_overlap(a: Array, b: Array, c: Array, d: Array) -> float:
    """Length of the overlap of the projections of segment ``cd`` and segment ``ab`` on ``ab``."""
    u = (b - a) / math.hypot(*(b - a))
    lo = max(0.0, min(float((c - a) @ u), float((d - a) @ u)))
    hi = min(math.hypot(*(b - a)), max(float((c - a) @ u), float((d - a) @ u)))
    return hi - lo


DepthArrays = tuple[Array, Array, Array, Array, Array, Array, Array]
