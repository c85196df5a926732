"""Whether vertices make a valid polygon: simple (no self-intersection, by a Shamos-Hoey sweep with exact
orientation predicates), counter-clockwise, no repeated vertices or zero-length edges, within a tolerance."""

from __future__ import annotations

import math

import numpy as np

from synth._types import Array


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


def _cross2(a: Array, b: Array) -> float:
    return float(a[0] * b[1] - a[1] * b[0])
