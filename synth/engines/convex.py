"""Exact convex decomposition of a simple polygon: ear-clipping triangulation, then Hertel-Mehlhorn merging.

Physics engines collide convex shapes only, so a non-convex fixed polygon (an L, a hole, a chamfered hole)
is given to them as convex pieces whose union is the polygon. The pieces use the polygon's own vertices
(every diagonal joins two of them), so each piece is a list of vertex *indices* and an edge ``k`` of the
polygon (vertex ``k`` to ``k + 1``) is an edge of exactly one piece: a contact feature of the polygon can
be found in its piece without any geometric search.

Method
------
1. Vertices at a straight angle (cross product of the adjacent edges within ``1e-12`` of their length
   product) are set aside; they are put back into the boundary edge of the piece that contains them at the end.
2. Ear clipping (Meisters' two-ears theorem: a simple polygon with ``n > 3`` vertices has an ear, a convex
   vertex whose triangle with its neighbours contains no other vertex, on or inside): ``n - 2`` triangles
   joined by ``n - 3`` diagonals. ``O(n^2)`` time.
3. Hertel-Mehlhorn: a diagonal is removed when the two pieces it separates form a convex polygon (only its
   two end points can become reflex). The result has at most ``2 r + 1`` pieces, ``r`` the number of reflex
   vertices, at most 4 times the fewest possible.

Counter-clockwise input (``conventions.md``) and counter-clockwise pieces.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from synth.errors import InputError

Array = NDArray[np.float64]

#: Relative size of a cross product ``|a x b| / (|a| |b|)`` below which three points count as collinear.
COLLINEAR_TOL = 1e-12


def _turn(p: Array, v: Array, q: Array) -> int:
    """+1 for a left (convex, counter-clockwise) turn ``p -> v -> q``, -1 for a right (reflex) turn, 0 for a
    straight angle (relative to the edge lengths, :data:`COLLINEAR_TOL`)."""
    a0, a1 = v[0] - p[0], v[1] - p[1]
    b0, b1 = q[0] - v[0], q[1] - v[1]
    c = float(a0 * b1 - a1 * b0)
    if abs(c) <= COLLINEAR_TOL * float(np.hypot(a0, a1) * np.hypot(b0, b1)):
        return 0
    return 1 if c > 0 else -1


def reflex_vertices(vertices: Array) -> list[int]:
    """Indices of the reflex vertices (interior angle above pi) of a counter-clockwise polygon."""
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    return [k for k in range(n) if _turn(v[k - 1], v[k], v[(k + 1) % n]) < 0]


def _in_triangle(pts: Array, a: Array, b: Array, c: Array, tol: float) -> Array:
    """Which points lie inside or on the counter-clockwise triangle ``a, b, c`` (within ``tol``, a length)."""
    out = np.ones(len(pts), dtype=bool)
    for p, q in ((a, b), (b, c), (c, a)):
        d = q - p
        L = float(np.hypot(*d))
        side = (d[0] * (pts[:, 1] - p[1]) - d[1] * (pts[:, 0] - p[0])) / L  # >= 0 on the left (inside)
        out &= side >= -tol
    return out


def triangulate(vertices: Array) -> list[tuple[int, int, int]]:
    """Ear-clipping triangulation of a simple counter-clockwise polygon without straight-angle vertices:
    ``n - 2`` counter-clockwise triangles of vertex indices.

    Raises
    ------
    InputError
        When no ear is found (the polygon is not simple, or not counter-clockwise).
    """
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    scale = float(np.max(np.ptp(v, axis=0))) or 1.0
    tol = 1e-12 * scale
    idx = list(range(n))
    tris: list[tuple[int, int, int]] = []
    while len(idx) > 3:
        m = len(idx)
        pts = v[idx]
        for j in range(m):
            i0, i1, i2 = idx[j - 1], idx[j], idx[(j + 1) % m]
            if _turn(v[i0], v[i1], v[i2]) <= 0:
                continue
            inside = _in_triangle(pts, v[i0], v[i1], v[i2], tol)
            inside[[(j - 1) % m, j, (j + 1) % m]] = False
            # a vertex at the same place as a corner (a polygon touching itself) does not block the ear
            if inside.any():
                same = np.all(np.abs(pts[inside] - v[i0]) <= tol, axis=1) | np.all(
                    np.abs(pts[inside] - v[i2]) <= tol, axis=1)
                if not same.all():
                    continue
            tris.append((i0, i1, i2))
            del idx[j]
            break
        else:
            raise InputError(f"no ear among the {m} remaining vertices of a {n}-vertex polygon: it is not simple "
                             "or not counter-clockwise")
    tris.append((idx[0], idx[1], idx[2]))
    return tris


def _rotate_to(piece: list[int], first: int) -> list[int]:
    k = piece.index(first)
    return piece[k:] + piece[:k]


def _merge(p: list[int], q: list[int], a: int, b: int) -> list[int]:
    """The polygon of pieces ``p`` and ``q`` joined along their shared diagonal: ``a -> b`` is an edge of
    ``p`` and ``b -> a`` an edge of ``q`` (both counter-clockwise)."""
    pr = _rotate_to(p, b)          # b ... a   (p's edge a -> b closes it)
    qr = _rotate_to(q, a)          # a ... b   (q's edge b -> a closes it)
    return pr[:-1] + qr[:-1]       # b ... (before a), a ... (before b)


def _convex_at(v: Array, piece: list[int], k: int) -> bool:
    m = len(piece)
    j = piece.index(k)
    return _turn(v[piece[j - 1]], v[k], v[piece[(j + 1) % m]]) >= 0


def hertel_mehlhorn(vertices: Array, triangles: Sequence[tuple[int, int, int]]) -> list[list[int]]:
    """Merge the triangles of a triangulation into convex pieces by removing inessential diagonals."""
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    pieces: dict[int, list[int]] = {k: list(t) for k, t in enumerate(triangles)}
    owner: dict[tuple[int, int], int] = {}   # directed edge (a, b) -> the piece that has it
    for k, t in pieces.items():
        for j in range(3):
            owner[(t[j], t[(j + 1) % 3])] = k
    boundary = {(k, (k + 1) % n) for k in range(n)}
    diagonals = sorted({(min(a, b), max(a, b)) for (a, b) in owner if (a, b) not in boundary
                        and (b, a) not in boundary})
    for a, b in diagonals:
        kp, kq = owner[(a, b)], owner[(b, a)]
        merged = _merge(pieces[kp], pieces[kq], a, b)
        if not (_convex_at(v, merged, a) and _convex_at(v, merged, b)):
            continue
        del pieces[kq]
        del owner[(a, b)], owner[(b, a)]
        pieces[kp] = merged
        m = len(merged)
        for j in range(m):
            owner[(merged[j], merged[(j + 1) % m])] = kp
    return [pieces[k] for k in sorted(pieces)]


def convex_pieces(vertices: Array) -> list[list[int]]:
    """Convex pieces of a simple counter-clockwise polygon, as counter-clockwise lists of its vertex indices.

    A convex polygon is one piece. Every edge of the polygon is an edge of exactly one piece, the pieces'
    interiors are disjoint and their union is the polygon (see the module docstring).
    """
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
        raise InputError(f"convex_pieces needs an (n, 2) array of finite vertices with n >= 3, got shape {v.shape}")
    n = len(v)
    turns = [_turn(v[k - 1], v[k], v[(k + 1) % n]) for k in range(n)]
    if all(t >= 0 for t in turns):
        return [list(range(n))]
    keep = [k for k in range(n) if turns[k] != 0]
    # set aside the straight-angle vertices: decompose the polygon of the others, then put them back
    tris = triangulate(v[keep])
    pieces = hertel_mehlhorn(v[keep], tris)
    out = []
    for piece in pieces:
        full: list[int] = []
        m = len(piece)
        for j in range(m):
            a, b = keep[piece[j]], keep[piece[(j + 1) % m]]
            full.append(a)
            if piece[(j + 1) % m] == (piece[j] + 1) % len(keep):   # a boundary edge of the reduced polygon
                k = (a + 1) % n
                while k != b:
                    full.append(k)
                    k = (k + 1) % n
        out.append(full)
    return out


def piece_of_edge(pieces: Sequence[Sequence[int]], edge: int, n: int) -> int:
    """Index of the piece that has the polygon's edge ``edge`` (vertex ``edge`` to ``edge + 1``), ``n`` vertices."""
    a, b = edge % n, (edge + 1) % n
    for k, piece in enumerate(pieces):
        m = len(piece)
        if any(piece[j] == a and piece[(j + 1) % m] == b for j in range(m)):
            return k
    raise InputError(f"edge {edge} is in none of the pieces (not a decomposition of this {n}-vertex polygon)")


def pieces_of_vertex(pieces: Sequence[Sequence[int]], vertex: int) -> list[int]:
    """Indices of the pieces that have the polygon's vertex ``vertex`` (several at a vertex split by diagonals)."""
    return [k for k, piece in enumerate(pieces) if vertex in piece]
