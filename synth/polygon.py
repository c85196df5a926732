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

Array = NDArray[np.float64]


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
        v = np.array(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
            raise ValueError(f"a polygon needs an (n, 2) vertex array with n >= 3, got shape {v.shape}")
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

    def edge(self, k: int) -> tuple[Array, Array]:
        """End points ``(a, b)`` of edge ``k``, each shape ``(2,)``."""
        return self.vertices[k], self.vertices[(k + 1) % self.n]

    def edge_normal(self, k: int) -> Array:
        """Outward unit normal of edge ``k``: ``(d_y, -d_x) / |d|``, shape ``(2,)``."""
        d = self._edges[k]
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
        """Largest distance between two vertices [length]."""
        v = self.vertices
        d = v[:, None, :] - v[None, :, :]
        return float(np.sqrt(np.max(np.sum(d * d, axis=-1))))

    def transformed(self, x: float, y: float, phi: float) -> Array:
        """Vertices mapped by the pose ``(x, y, phi)``: ``p + R(phi) v``, shape ``(n, 2)``."""
        c, s = math.cos(phi), math.sin(phi)
        return self.vertices @ np.array(((c, s), (-s, c))) + np.array((x, y))  # rows: R v


def polygon_defects(vertices: Array, tol: float) -> list[str]:
    """Reasons why a vertex list is not a valid counter-clockwise simple polygon.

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
    out: list[str] = []
    for k in range(n):
        if np.linalg.norm(v[(k + 1) % n] - v[k]) <= tol:
            out.append(f"vertices {k} and {(k + 1) % n} coincide (zero-length edge {k})")
    for i in range(n):
        for j in range(i + 2, n):
            if np.linalg.norm(v[i] - v[j]) <= tol and not (i == 0 and j == n - 1):
                out.append(f"vertices {i} and {j} are repeated")
    if out:
        return out
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            a, b = v[i], v[(i + 1) % n]
            c, d = v[j], v[(j + 1) % n]
            if segments_intersect(a, b, c, d, tol):
                out.append(f"edges {i} and {j} intersect (the polygon is self-intersecting)")
                return out
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    diam = max(float(np.max(np.ptp(v, axis=0))), tol)
    if abs(area2) <= tol * diam:
        out.append("the polygon has zero area (all vertices collinear)")
    elif area2 < 0:
        out.append("the vertices are clockwise; list them counter-clockwise")
    return out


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
    interiors are disjoint up to ``tol``.
    """
    for i in range(p.shape[0]):
        for j in range(q.shape[0]):
            if segments_cross(p[i], p[(i + 1) % p.shape[0]], q[j], q[(j + 1) % q.shape[0]], tol):
                return f"edge {i} of the first crosses edge {j} of the second"
    for i in range(p.shape[0]):
        if point_depth(q, p[i]) > tol:
            return f"vertex {i} of the first lies inside the second"
    for j in range(q.shape[0]):
        if point_depth(p, q[j]) > tol:
            return f"vertex {j} of the second lies inside the first"
    # Without proper crossings or vertices inside, the boundaries meet only where a vertex of one
    # lies on an edge of the other. Split every edge at those vertices: if the interiors overlap,
    # some piece runs through the other's interior, or the interiors coincide (then two collinear
    # edges overlap with the same direction, both interiors on their left).
    for first, (a_poly, b_poly) in (("first", (p, q)), ("second", (q, p))):
        k = _edge_inside(a_poly, b_poly, tol)
        if k is not None:
            other = "second" if first == "first" else "first"
            return f"edge {k} of the {first} passes through the interior of the {other}"
    for i in range(p.shape[0]):
        a, b = p[i], p[(i + 1) % p.shape[0]]
        for j in range(q.shape[0]):
            c, d = q[j], q[(j + 1) % q.shape[0]]
            if (float((b - a) @ (d - c)) > 0 and abs(_orient(a, b, c)) <= tol and abs(_orient(a, b, d)) <= tol
                    and _collinear_overlap(a, b, c, d) > tol):
                return f"edge {i} of the first and edge {j} of the second overlap with the interiors on the same side"
    return None


def _edge_inside(p: Array, q: Array, tol: float) -> int | None:
    """First edge of ``p`` with a piece (between the vertices of ``q`` lying on it) inside ``q``."""
    n = p.shape[0]
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        d = b - a
        L2 = float(d @ d)
        ts = [0.0, 1.0]
        ts += [min(1.0, max(0.0, float((w - a) @ d) / L2)) for w in q if _on_segment(a, b, w, tol)]
        ts.sort()
        for t0, t1 in zip(ts[:-1], ts[1:], strict=True):
            if (t1 - t0) * math.sqrt(L2) > tol and point_depth(q, a + 0.5 * (t0 + t1) * d) > tol:
                return i
    return None


def _collinear_overlap(a: Array, b: Array, c: Array, d: Array) -> float:
    """Length of the overlap of the projections of segment ``cd`` and segment ``ab`` on ``ab``."""
    u = (b - a) / math.hypot(*(b - a))
    lo = max(0.0, min(float((c - a) @ u), float((d - a) @ u)))
    hi = min(math.hypot(*(b - a)), max(float((c - a) @ u), float((d - a) @ u)))
    return hi - lo
