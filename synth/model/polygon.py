"""Simple polygons in the plane: mass properties, edges, normals and intersection tests.

Vertices are stored counter-clockwise (see ``conventions.md``); edge ``k`` joins vertex ``k``
to vertex ``(k + 1) mod n`` and its outward normal is ``(d_y, -d_x) / |d|`` for the edge
direction ``d``. Lengths are in the problem's unit of length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from synth._types import Array
from synth.checks import check_index, check_number, show
from synth.errors import InputError


def _cross2(a: Array, b: Array) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class Polygon:
    """A simple polygon given by its vertices, shape ``(n, 2)``, in counter-clockwise order.

    The constructor only checks the array shape; :func:`polygon_defects` lists what makes a
    vertex list unusable (clockwise, repeated vertices, self-intersection).
    """

    vertices: Array
    _edges: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            v = np.array(self.vertices, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"a polygon needs an (n, 2) vertex array of numbers, got {type(self.vertices).__name__} "
                             f"{show(self.vertices)}") from None
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
            raise InputError(f"a polygon needs an (n, 2) vertex array with n >= 3, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            k = int(np.flatnonzero(~np.isfinite(v).all(axis=1))[0])
            raise InputError(f"the polygon's vertices must be finite, vertex {k} is {v[k].tolist()}")
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        e = np.roll(v, -1, axis=0) - v
        e.setflags(write=False)
        object.__setattr__(self, "_edges", e)

    @cached_property
    def points(self) -> tuple[tuple[float, float], ...]:
        """Vertices as plain-float pairs (for the hot paths)."""
        return tuple((float(x), float(y)) for x, y in self.vertices)

    @cached_property
    def normals(self) -> tuple[tuple[float, float], ...]:
        """Outward unit normals of the edges as plain-float pairs."""
        out = []
        for dx, dy in self._edges:
            L = math.hypot(dx, dy)
            out.append((float(dy) / L, float(-dx) / L))
        return tuple(out)

    @cached_property
    def edge_frames(self) -> tuple[Array, Array, Array, Array]:
        """Edge starts, directions, lengths and outward unit normals, shapes ``(n, 2)``, ``(n, 2)``,
        ``(n,)``, ``(n, 2)``."""
        d = self._edges
        L = np.hypot(d[:, 0], d[:, 1])
        return self.vertices, d, L, np.column_stack((d[:, 1], -d[:, 0])) / L[:, None]

    @cached_property
    def edge_arrays(self) -> tuple[Array, Array, Array]:
        """Edge starts, ends and directions, each shape ``(n, 2)``."""
        return self.vertices, np.roll(self.vertices, -1, axis=0), self._edges

    @cached_property
    def segment_map(self) -> tuple[Array, Array, Array]:
        """``(M, c, 1/L)`` with ``p @ M - c = [gap_e(p) | s_e(p) - 1/2]`` for a point ``p``, shape ``(2n,)``:
        the signed distance from every edge's line (positive outside) and the position along the edge
        (``s`` = 0 at its start, 1 at its end, so ``|s - 1/2| <= 1/2`` on the segment); ``L`` the edge
        lengths."""
        a, d, L, nrm = self.edge_frames
        ds = d / (L * L)[:, None]
        M = np.hstack((nrm.T, ds.T))
        c = np.concatenate(((a * nrm).sum(axis=1), (a * ds).sum(axis=1) + 0.5))
        return M, c, 1.0 / L

    def segment_bounds(self, tol: float) -> Array:
        """Bounds on ``|p @ M - c|`` (:attr:`segment_map`) for a point within ``tol`` of each edge segment:
        ``tol`` on the gaps and ``1/2 + tol / L`` on ``s - 1/2``, shape ``(2n,)`` (kept per ``tol``)."""
        cache: dict[float, Array] = self.__dict__.setdefault("_segment_bounds", {})
        got = cache.get(tol)
        if got is None:
            check_number(tol, "tol", 0.0)
            inv_len = self.segment_map[2]
            got = cache[tol] = np.concatenate((np.full(inv_len.shape[0], tol), 0.5 + tol * inv_len))
        return got

    @cached_property
    def depth_arrays(self) -> DepthArrays:
        """:func:`depth_arrays` of this polygon (for :func:`deepest_inside`)."""
        return depth_arrays(*self.edge_arrays)

    @property
    def n(self) -> int:
        """Number of vertices (and of edges)."""
        return int(self.vertices.shape[0])

    def _index(self, k: int) -> int:
        if type(k) is not int or not 0 <= k < self.vertices.shape[0]:
            return check_index(k, self.n, "k")
        return k

    def edge(self, k: int) -> tuple[Array, Array]:
        """End points ``(a, b)`` of edge ``k`` (``0 <= k < n``), each shape ``(2,)``."""
        k = self._index(k)
        return self.vertices[k], self.vertices[(k + 1) % self.n]

    def edge_normal(self, k: int) -> Array:
        """Outward unit normal of edge ``k`` (``0 <= k < n``): ``(d_y, -d_x) / |d|``, shape ``(2,)``."""
        d = self._edges[self._index(k)]
        return np.array([d[1], -d[0]]) / math.hypot(d[0], d[1])

    @property
    def signed_area(self) -> float:
        """Shoelace area, positive when the vertices are counter-clockwise [length^2]."""
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        return 0.5 * float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))

    @property
    def area(self) -> float:
        """Area [length^2]."""
        return abs(self.signed_area)

    @property
    def centroid(self) -> Array:
        """Centroid of the uniform lamina, shape ``(2,)`` [length]."""
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        cr = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
        a = 0.5 * float(np.sum(cr))
        cx = float(np.sum((v[:, 0] + w[:, 0]) * cr)) / (6.0 * a)
        cy = float(np.sum((v[:, 1] + w[:, 1]) * cr)) / (6.0 * a)
        return np.array([cx, cy])

    @property
    def polar_moment(self) -> float:
        """Second moment of area about the frame origin, ``I_o = int (x^2 + y^2) dA`` [length^4]."""
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        cr = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
        ix = np.sum(cr * (v[:, 1] ** 2 + v[:, 1] * w[:, 1] + w[:, 1] ** 2)) / 12.0
        iy = np.sum(cr * (v[:, 0] ** 2 + v[:, 0] * w[:, 0] + w[:, 0] ** 2)) / 12.0
        return float(ix + iy) * (1.0 if self.signed_area > 0 else -1.0)

    @property
    def radius_of_gyration(self) -> float:
        """``rho = sqrt(I_o / area)`` about the frame origin, uniform density [length]."""
        return math.sqrt(self.polar_moment / self.area)

    @cached_property
    def diameter(self) -> float:
        """Largest distance between two vertices [length] (attained by two vertices of the convex hull)."""
        h = self.vertices[convex_hull(self.vertices)]
        if h.shape[0] <= 2048:
            d = h[:, None, :] - h[None, :, :]
            return float(np.sqrt(np.max(np.sum(d * d, axis=-1))))
        return math.sqrt(_calipers_max_d2(h.tolist()))

    def transformed(self, x: float, y: float, phi: float) -> Array:
        """Vertices mapped by the pose ``(x, y, phi)`` (finite numbers): ``p + R(phi) v``, shape ``(n, 2)``."""
        try:
            ok = math.isfinite(x) and math.isfinite(y) and math.isfinite(phi)
        except TypeError:
            ok = False
        if not ok:
            for name, value in (("x", x), ("y", y), ("phi", phi)):
                check_number(value, name)
        c, s = math.cos(phi), math.sin(phi)
        return self.vertices @ np.array(((c, s), (-s, c))) + np.array((x, y))  # rows: R v


def convex_hull(points: Array) -> NDArray[np.intp]:
    """Indices of the vertices of the convex hull of ``points`` (shape ``(n, 2)``), counter-clockwise,
    collinear points left out (Andrew's monotone chain with exact orientation tests, ``O(n log n)``)."""
    pts = [(float(x), float(y)) for x, y in points]
    order = sorted(range(len(pts)), key=pts.__getitem__)
    if len(order) < 3:
        return np.array(order, dtype=np.intp)

    def chain(idx: list[int]) -> list[int]:
        out: list[int] = []
        for k in idx:
            while len(out) >= 2 and _orient_sign(*pts[out[-2]], *pts[out[-1]], *pts[k]) <= 0:
                out.pop()
            out.append(k)
        return out

    lower, upper = chain(order), chain(order[::-1])
    hull = lower[:-1] + upper[:-1]
    return np.array(hull if hull else order[:1], dtype=np.intp)


def _calipers_max_d2(h: list[list[float]]) -> float:
    """Largest squared distance between two points of the convex polygon ``h`` (CCW, no collinear
    vertices), over its antipodal pairs (rotating calipers, ``O(h)``)."""
    m = len(h)

    def area2(a: list[float], b: list[float], c: list[float]) -> float:
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def d2(a: list[float], b: list[float]) -> float:
        dx, dy = a[0] - b[0], a[1] - b[1]
        return dx * dx + dy * dy

    best, j = 0.0, 1
    for i in range(m):
        a, b = h[i], h[(i + 1) % m]
        while area2(a, b, h[(j + 1) % m]) > area2(a, b, h[j]):
            j = (j + 1) % m
        best = max(best, d2(a, h[j]), d2(b, h[j]))
    return best


def polygon_defects(vertices: Array, tol: float) -> list[str]:
    """Reasons why a vertex list is not a valid counter-clockwise simple polygon.

    Checked in this order, the first kind found being reported: zero-length edges (consecutive
    vertices within ``tol``), repeated vertices (any two within ``tol``), self-intersection (two
    non-adjacent edges that share a point, or a vertex within about ``tol`` of an edge it does not
    belong to), zero area, clockwise order. The intersection test is a Shamos-Hoey sweep with exact
    orientation predicates, run along x and along y: ``O(n log n)`` for ``n`` vertices.

    Parameters
    ----------
    vertices : array, shape (n, 2)
        Candidate vertices [length].
    tol : float
        Length below which two vertices count as repeated [length].

    Returns
    -------
    list of str
        Empty when the polygon is valid.
    """
    v = np.asarray(vertices, dtype=float)
    n = v.shape[0]
    tol = float(tol) if tol > 0 else 0.0  # also maps nan to 0
    out: list[str] = []
    step = np.roll(v, -1, axis=0) - v
    short = np.flatnonzero(np.sqrt(step[:, 0] * step[:, 0] + step[:, 1] * step[:, 1]) <= tol)
    out += [f"vertices {k} and {(k + 1) % n} coincide (zero-length edge {k})" for k in short.tolist()]
    out += [f"vertices {i} and {j} are repeated" for i, j in _close_vertex_pairs(v, tol)]
    if out:
        return out
    pts = [(float(x), float(y)) for x, y in v]
    hit = _sweep_defect(pts, tol)
    if hit is None:
        hit = _sweep_defect([(y, x) for x, y in pts], tol)
    if hit is not None:
        return [f"edges {hit[0]} and {hit[1]} intersect (the polygon is self-intersecting)"]
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    diam = max(float(np.max(np.ptp(v, axis=0))), tol)
    if abs(area2) <= tol * diam:
        out.append("the polygon has zero area (all vertices collinear)")
    elif area2 < 0:
        out.append("the vertices are clockwise; list them counter-clockwise")
    return out


def _close_vertex_pairs(v: Array, tol: float) -> list[tuple[int, int]]:
    """Pairs ``i < j`` of vertices within ``tol`` of each other that are not joined by an edge, sorted.

    Bucketed on a grid of cell ``tol``: a vertex is compared with the vertices of its own and the
    eight neighbouring cells only (exact duplicates only, when ``tol`` is 0 or negligible).
    """
    n = v.shape[0]
    pts = v.tolist()
    cell = (v - v.min(axis=0)) / tol if tol > 0 else None
    pairs: list[tuple[int, int]] = []
    if cell is None or not np.all(np.isfinite(cell)):
        same: dict[tuple[float, float], list[int]] = {}
        for k, (x, y) in enumerate(pts):
            same.setdefault((x, y), []).append(k)
        pairs = [(a, b) for g in same.values() for i, a in enumerate(g) for b in g[i + 1:]]
    else:
        keys = [(int(a), int(b)) for a, b in np.floor(cell).tolist()]
        cells: dict[tuple[int, int], list[int]] = {}
        for k, key in enumerate(keys):
            cells.setdefault(key, []).append(k)
        for k, (cx, cy) in enumerate(keys):
            x, y = pts[k]
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for j in cells.get((cx + dx, cy + dy), ()):
                        if j > k and math.hypot(pts[j][0] - x, pts[j][1] - y) <= tol:
                            pairs.append((k, j))
    return sorted((i, j) for i, j in pairs if j - i != 1 and not (i == 0 and j == n - 1))


#: Error bound of the floating-point 2-D orientation determinant (Shewchuk's ``ccwerrboundA``).
_ORIENT_BOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53
#: Below this the products may have lost digits to underflow and the bound above does not hold.
_ORIENT_TINY = 1e-280


def _orient_sign(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> int:
    """Exact sign of ``(b - a) x (c - a)``: 1 when ``c`` is left of the directed line ``a -> b``, -1 right, 0 on it.

    A floating-point filter decides almost every case; the rest is computed in rationals.
    """
    left = (bx - ax) * (cy - ay)
    right = (by - ay) * (cx - ax)
    det = left - right
    bound = _ORIENT_BOUND * (abs(left) + abs(right))
    if bound > _ORIENT_TINY:
        if det > bound:
            return 1
        if det < -bound:
            return -1
    elif left == 0.0 and right == 0.0 and (bx == ax or cy == ay) and (by == ay or cx == ax):
        return 0  # both products are exactly zero (a zero factor, not underflow)
    from fractions import Fraction

    F = Fraction
    exact = (F(bx) - F(ax)) * (F(cy) - F(ay)) - (F(by) - F(ay)) * (F(cx) - F(ax))
    return (exact > 0) - (exact < 0)


def _segments_meet(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float],
                   s: tuple[float, float]) -> bool:
    """Whether the closed segments ``pq`` and ``rs`` share a point (exact)."""
    d1 = _orient_sign(*r, *s, *p)
    d2 = _orient_sign(*r, *s, *q)
    d3 = _orient_sign(*p, *q, *r)
    d4 = _orient_sign(*p, *q, *s)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True

    def within(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> bool:
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    return ((d1 == 0 and within(r, s, p)) or (d2 == 0 and within(r, s, q)) or (d3 == 0 and within(p, q, r))
            or (d4 == 0 and within(p, q, s)))


def _sweep_defect(pts: list[tuple[float, float]], tol: float) -> tuple[int, int] | None:
    """Two edges of the closed polygon ``pts`` that meet although they are not adjacent, or ``None``.

    Shamos-Hoey sweep in lexicographic ``(x, y)`` order (vertical edges act as slightly tilted):
    the active edges are kept sorted bottom to top; an edge is compared with its neighbours when it
    is inserted and the neighbours of a removed edge with each other, which finds an intersection
    when there is one. At each vertex the edges just below and above it are also checked for a
    vertical distance ``<= tol``: so a vertex near an edge it does not belong to counts as an
    intersection (the caller runs the sweep along y as well, for steep edges). Assumes distinct
    vertices. Returns the pair ``(i, j)``, ``i < j``, of edge indices (edge ``k`` joins vertices
    ``k`` and ``k + 1``).
    """
    n = len(pts)
    order = sorted(range(n), key=pts.__getitem__)
    left = [0] * n  # left (lexicographically smaller) end of edge k, and its right end
    right = [0] * n
    for k in range(n):
        a, b = k, (k + 1) % n
        left[k], right[k] = (a, b) if pts[a] < pts[b] else (b, a)
    status: list[int] = []  # active edges, bottom to top

    def adjacent(e: int, f: int) -> bool:
        return (e - f) % n in (1, n - 1)

    def pair(e: int, f: int) -> tuple[int, int]:
        return (e, f) if e < f else (f, e)

    def meet(e: int, f: int) -> bool:
        if adjacent(e, f):  # they share one vertex; an overlap beyond it puts a vertex on a non-incident edge
            return False
        return _segments_meet(pts[left[e]], pts[right[e]], pts[left[f]], pts[right[f]])

    for v in order:
        px, py = pts[v]
        incident = ((v - 1) % n, v)
        for e in incident:
            if right[e] == v:
                i = status.index(e)
                del status[i]
                if 0 < i < len(status) and meet(status[i - 1], status[i]):
                    return pair(status[i - 1], status[i])
        # binary search: the number of active edges below the vertex
        lo, hi = 0, len(status)
        while lo < hi:
            mid = (lo + hi) // 2
            s = status[mid]
            (ax, ay), (bx, by) = pts[left[s]], pts[right[s]]
            side = _orient_sign(ax, ay, bx, by, px, py)
            if side == 0:  # the vertex lies on an edge it does not belong to
                own = [e for e in incident if not adjacent(e, s)]
                if own:
                    return pair(own[0], s)
                side = 1  # a triangle: its area test reports it
            if side > 0:
                lo = mid + 1
            else:
                hi = mid
        for i in (lo - 1, lo):
            if 0 <= i < len(status):
                s = status[i]
                (ax, ay), (bx, by) = pts[left[s]], pts[right[s]]
                if bx != ax and abs(py - (ay + (px - ax) * ((by - ay) / (bx - ax)))) <= tol:
                    own = [e for e in incident if not adjacent(e, s)]
                    if own:
                        return pair(own[0], s)
        new = [e for e in incident if left[e] == v]
        if len(new) == 2:
            (ax, ay), (bx, by) = pts[right[new[0]]], pts[right[new[1]]]
            if _orient_sign(px, py, ax, ay, bx, by) < 0:
                new.reverse()  # bottom one first
        status[lo:lo] = new
        if new:
            if lo > 0 and meet(status[lo - 1], status[lo]):
                return pair(status[lo - 1], status[lo])
            top = lo + len(new)
            if top < len(status) and meet(status[top - 1], status[top]):
                return pair(status[top - 1], status[top])
    return None


def _orient(a: Array, b: Array, c: Array) -> float:
    """Signed distance of ``c`` from the line through ``a`` and ``b`` (positive on the left)."""
    d = b - a
    return _cross2(d, c - a) / math.hypot(d[0], d[1])


def _on_segment(a: Array, b: Array, p: Array, tol: float) -> bool:
    d = b - a
    L2 = float(d @ d)
    t = float((p - a) @ d) / L2
    L = math.sqrt(L2)
    return -tol / L <= t <= 1 + tol / L and abs(_orient(a, b, p)) <= tol


def segments_intersect(a: Array, b: Array, c: Array, d: Array, tol: float) -> bool:
    """Whether closed segments ``ab`` and ``cd`` share a point (within ``tol``)."""
    o1, o2 = _orient(a, b, c), _orient(a, b, d)
    o3, o4 = _orient(c, d, a), _orient(c, d, b)
    if ((o1 > tol and o2 < -tol) or (o1 < -tol and o2 > tol)) and (
        (o3 > tol and o4 < -tol) or (o3 < -tol and o4 > tol)
    ):
        return True
    return any(
        (
            _on_segment(a, b, c, tol),
            _on_segment(a, b, d, tol),
            _on_segment(c, d, a, tol),
            _on_segment(c, d, b, tol),
        )
    )


def segments_cross(a: Array, b: Array, c: Array, d: Array, tol: float) -> bool:
    """Whether segments ``ab`` and ``cd`` cross properly: each strictly separates the other's ends
    by more than ``tol``. Touching and collinear overlap do not count."""
    o1, o2 = _orient(a, b, c), _orient(a, b, d)
    o3, o4 = _orient(c, d, a), _orient(c, d, b)
    return ((o1 > tol and o2 < -tol) or (o1 < -tol and o2 > tol)) and (
        (o3 > tol and o4 < -tol) or (o3 < -tol and o4 > tol)
    )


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


DepthArrays = tuple[Array, Array, Array, Array, Array, Array, Array]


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


class Placement(NamedTuple):
    """The mobile polygon at a pose: its vertices in {W}, shape ``(n, 2)``, and every fixed polygon's
    vertices in the mobile frame {T}, stacked (shape ``(sum n_f, 2)``) and per polygon (views)."""

    world: Array
    fixed_stacked: Array
    fixed: tuple[Array, ...]


def place(mobile: Polygon, fixed: tuple[Polygon, ...], x: float, y: float, phi: float) -> Placement:
    """:class:`Placement` of ``mobile`` among ``fixed`` at pose ``(x, y, phi)`` (shared by contact detection
    and the penetration test at the same pose)."""
    if len(fixed) == 1:
        stacked = to_frame(fixed[0].vertices, x, y, phi)
    else:
        stacked = to_frame(np.vstack([f.vertices for f in fixed]), x, y, phi) if fixed else np.zeros((0, 2))
    parts, a = [], 0
    for f in fixed:
        parts.append(stacked[a:a + f.n])
        a += f.n
    return Placement(mobile.transformed(x, y, phi), stacked, tuple(parts))


def to_frame(pts: Array, x: float, y: float, phi: float) -> Array:
    """Points ``pts`` (shape (k, 2), in {W}) in the frame of pose ``(x, y, phi)``: ``R(phi)^T (p - (x, y))``."""
    c, s = math.cos(phi), math.sin(phi)
    return (pts - np.array((x, y))) @ np.array(((c, -s), (s, c)))  # rows: R^T (p - t)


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
