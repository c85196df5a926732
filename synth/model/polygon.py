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
from synth.model.overlap import DepthArrays, depth_arrays
from synth.model.simple import _orient_sign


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
        c, s = _rotation(x, y, phi)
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
































class Placement(NamedTuple):
    """The mobile polygon at a pose: its vertices in {W} (``n`` pairs ``[x, y]``), and every fixed polygon's
    vertices in the mobile frame {T}, stacked (``sum n_f`` pairs) and per polygon; plain floats, for the per-step
    tests of the simulator (contact detection, penetration)."""

    world: list[list[float]]
    fixed_stacked: list[list[float]]
    fixed: tuple[list[list[float]], ...]


def place(mobile: Polygon, fixed: tuple[Polygon, ...], x: float, y: float, phi: float) -> Placement:
    """:class:`Placement` of ``mobile`` among ``fixed`` at pose ``(x, y, phi)`` (shared by contact detection
    and the penetration test at the same pose): ``t + R(phi) v`` and ``R(phi)^T (p - t)``, the numbers of
    :meth:`Polygon.transformed` and :func:`to_frame` to round-off, on plain floats (for the few vertices of a
    control loop about 10 % of a sweep's time less than the array products, whose cost is numpy's per-call
    overhead)."""
    c, s = _rotation(x, y, phi)
    world = [[vx * c - vy * s + x, vx * s + vy * c + y] for vx, vy in mobile.points]
    parts = tuple([[(px - x) * c + (py - y) * s, (py - y) * c - (px - x) * s] for px, py in f.points] for f in fixed)
    stacked = parts[0] if len(parts) == 1 else [p for part in parts for p in part]
    return Placement(world, stacked, parts)


def _rotation(x: float, y: float, phi: float) -> tuple[float, float]:
    """``(cos phi, sin phi)`` of a pose whose ``x``, ``y``, ``phi`` are finite numbers (else the error naming the
    first that is not)."""
    try:
        ok = math.isfinite(x) and math.isfinite(y) and math.isfinite(phi)
    except TypeError:
        ok = False
    if not ok:
        for name, value in (("x", x), ("y", y), ("phi", phi)):
            check_number(value, name)
    return math.cos(phi), math.sin(phi)


def to_frame(pts: Array, x: float, y: float, phi: float) -> Array:
    """Points ``pts`` (shape (k, 2), in {W}) in the frame of pose ``(x, y, phi)``: ``R(phi)^T (p - (x, y))``."""
    c, s = math.cos(phi), math.sin(phi)
    return (pts - np.array((x, y))) @ np.array(((c, -s), (s, c)))  # rows: R^T (p - t)


















