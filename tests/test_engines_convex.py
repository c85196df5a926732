"""Convex decomposition (synth.engines.convex), checked against independent geometry: areas by the shoelace
formula, point membership by matplotlib's ray casting, convexity by orientation tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from synth import load_problem
from synth.engines.convex import convex_pieces, piece_of_edge, pieces_of_vertex, reflex_vertices, triangulate
from synth.errors import InputError
from tests.strategies import SETTINGS


def shoelace(v: np.ndarray) -> float:
    w = np.roll(v, -1, axis=0)
    return 0.5 * float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))


def is_convex_ccw(v: np.ndarray) -> bool:
    n = len(v)
    scale = float(np.max(np.ptp(v, axis=0))) ** 2
    for k in range(n):
        a, b, c = v[k - 1], v[k], v[(k + 1) % n]
        cr = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        if cr < -1e-12 * scale:
            return False
    return shoelace(v) > 0


@st.composite
def star_polygons(draw: st.DrawFn) -> np.ndarray:
    """Simple counter-clockwise polygons, star-shaped about the origin: sorted distinct angles, random radii
    (non-convex whenever a radius dips), sometimes with an extra vertex at the middle of an edge."""
    n = draw(st.integers(4, 14))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    ang = np.cumsum(gaps) / gaps.sum() * 2 * math.pi
    r = np.array(draw(st.lists(st.floats(0.15, 1.0), min_size=n, max_size=n)))
    v = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    if draw(st.booleans()):
        k = draw(st.integers(0, n - 1))
        mid = 0.5 * (v[k] + v[(k + 1) % n])
        v = np.insert(v, k + 1, mid, axis=0)
    return v


def check_decomposition(v: np.ndarray, pieces: list[list[int]]) -> None:
    n = len(v)
    # every piece convex and counter-clockwise
    for p in pieces:
        assert len(set(p)) == len(p) >= 3
        assert is_convex_ccw(v[p]), f"piece {p} is not convex"
    # areas add up to the polygon's
    assert math.isclose(sum(shoelace(v[p]) for p in pieces), shoelace(v), rel_tol=1e-9)
    # every polygon edge is an edge of exactly one piece
    for k in range(n):
        owners = [i for i, p in enumerate(pieces)
                  if any(p[j] == k and p[(j + 1) % len(p)] == (k + 1) % n for j in range(len(p)))]
        assert len(owners) == 1, f"edge {k} is in pieces {owners}"
    # points inside the polygon are in exactly one piece, points outside in none (away from boundaries)
    rng = np.random.default_rng(0)
    lo, hi = v.min(axis=0), v.max(axis=0)
    pts = rng.uniform(lo, hi, size=(400, 2))
    poly = Path(v)
    inside = poly.contains_points(pts)
    counts = sum(Path(v[p]).contains_points(pts).astype(int) for p in pieces)
    # ray casting is ambiguous on the shared diagonals: leave out points within 1e-9 of a piece's boundary
    near = np.zeros(len(pts), dtype=bool)
    for p in pieces:
        q = v[p]
        for j in range(len(q)):
            a, b = q[j], q[(j + 1) % len(q)]
            d = b - a
            t = np.clip(((pts - a) @ d) / (d @ d), 0, 1)
            near |= np.linalg.norm(pts - (a + t[:, None] * d), axis=1) < 1e-9
    ok = ~near
    assert np.all(counts[ok] == inside[ok].astype(int))


@settings(**SETTINGS)
@given(star_polygons())
def test_pieces_partition_the_polygon_into_convex_parts(v: np.ndarray) -> None:
    """The pieces are convex, counter-clockwise, cover the polygon exactly once, and own each polygon edge once."""
    check_decomposition(v, convex_pieces(v))


@settings(**SETTINGS)
@given(star_polygons())
def test_hertel_mehlhorn_bound_on_the_piece_count(v: np.ndarray) -> None:
    """At most 2 r + 1 pieces for r reflex vertices (every diagonal kept is essential at a reflex end point)."""
    r = len(reflex_vertices(v))
    assert len(convex_pieces(v)) <= 2 * r + 1


@settings(**SETTINGS)
@given(star_polygons())
def test_triangulation_has_n_minus_2_triangles_of_the_polygons_area(v: np.ndarray) -> None:
    """Ear clipping gives n - 2 counter-clockwise triangles whose areas sum to the polygon's."""
    def turn(k: int) -> float:
        a, b = v[k] - v[k - 1], v[(k + 1) % len(v)] - v[k]
        return float(a[0] * b[1] - a[1] * b[0])

    keep = [k for k in range(len(v)) if abs(turn(k)) > 1e-9]
    w = v[keep]
    tris = triangulate(w)
    assert len(tris) == len(w) - 2
    assert all(shoelace(w[list(t)]) > 0 for t in tris)
    assert math.isclose(sum(shoelace(w[list(t)]) for t in tris), shoelace(w), rel_tol=1e-9)


def test_a_convex_polygon_is_one_piece_in_its_own_order() -> None:
    """A convex polygon (here with a straight-angle vertex) is returned whole."""
    v = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]], dtype=float)
    assert convex_pieces(v) == [[0, 1, 2, 3, 4]]


@pytest.mark.parametrize(("path", "expected"), [
    ("problems/ladder-against-wall.toml", 2),          # the L: wall and floor
    ("problems/peg-in-hole-two-contacts.toml", 3),     # the hole: two walls and the bottom
    ("problems/peg-at-chamfer.toml", 3),               # the chamfered hole
])
def test_the_fixed_polygons_of_the_problem_files_decompose(path: str, expected: int) -> None:
    """The non-convex fixed polygons of problems/ decompose into the fewest convex pieces (2 r + 1 bound
    aside, these are optimal: an L needs 2, a hole 3)."""
    p = load_problem(path)
    v = p.fixed[0].vertices
    pieces = convex_pieces(v)
    check_decomposition(v, pieces)
    assert len(pieces) == expected


def test_the_l_shape_has_its_reflex_corner_in_both_pieces() -> None:
    """The ladder's L: the reflex corner (vertex 3) is in both pieces, each wall edge in one."""
    v = load_problem("problems/ladder-against-wall.toml").fixed[0].vertices
    pieces = convex_pieces(v)
    assert reflex_vertices(v) == [3]
    assert len(pieces_of_vertex(pieces, 3)) == 2
    assert {piece_of_edge(pieces, 2, len(v)), piece_of_edge(pieces, 3, len(v))} == {0, 1}


def test_a_clockwise_polygon_is_refused() -> None:
    """A clockwise vertex list has no ear: a clear error, not a wrong decomposition."""
    v = np.array([[0, 0], [0, 2], [1, 1], [2, 2], [2, 0]], dtype=float)  # a notched square, clockwise
    with pytest.raises(InputError, match="not simple or not counter-clockwise"):
        convex_pieces(v)
