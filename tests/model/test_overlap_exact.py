"""Overlap of polygons against exact geometry with known answers.

Squares, diamonds, triangles and rectangles whose vertices, depths and orientation distances are exact binary
fractions, so that every tolerance of :mod:`synth.model.overlap` is tested on both sides and at equality; the
answers come from the construction (which edge is the chord, which vertex pokes in, by how much), from exact
rational arithmetic, or from independent half-plane computations for convex polygons.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import Polygon
from synth.analysis.depth import deepest_inside_floats
from synth.model.overlap import (
    _edge_inside,
    _edges_near,
    _vertices_near,
    deepest_inside,
    depth_arrays,
    penetration,
    point_depth,
    points_depth,
)

from ..strategies import SETTINGS, Array, rot
from .test_polygon import SQUARE, clip_area, convex_polygons

TOL = 2.0**-20  # an exact binary fraction: tol, tol / 2, 1 +- tol and tol**2 are exact
SQ2 = 2.0 * SQUARE  # [0, 2]^2
DIAMOND = np.array([[1.0, 0.0], [2.0, 1.0], [1.0, 2.0], [0.0, 1.0]])  # inscribed in SQ2, vertices on its edges
# a rectangle inside SQ2 sharing three of its sides; edge 2, (0, 1) -> (2, 1), is the chord through SQ2's interior
RECT = np.array([[2.0, 2.0], [0.0, 2.0], [0.0, 1.0], [2.0, 1.0]])
PLUS_H = np.array([[0.0, 1.0], [3.0, 1.0], [3.0, 2.0], [0.0, 2.0]])  # the bars of a plus sign: edges cross,
PLUS_V = np.array([[1.0, 0.0], [2.0, 0.0], [2.0, 3.0], [1.0, 3.0]])  # no vertex of either inside the other


def convex_depth(poly: Array, pt: Array) -> float:
    """Signed depth in a convex CCW polygon from its half-planes: the smallest signed distance to an edge line
    (positive inside), which inside a convex polygon is the distance to the boundary."""
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    return float(np.min((d[:, 0] * (pt[1] - a[:, 1]) - d[:, 1] * (pt[0] - a[:, 0])) / np.hypot(d[:, 0], d[:, 1])))


def _beyond(a: Array, b: Array, c: Array, tol: float) -> int:
    """Exact side of ``c`` from the line ``a b`` with margin ``tol``: +1 farther than tol on the left, -1 on the
    right, 0 within tol (rational arithmetic on the binary coordinates)."""
    ax, ay, bx, by, cx, cy = (Fraction(float(v)) for v in (*a, *b, *c))
    cr = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if cr * cr <= Fraction(tol) ** 2 * ((bx - ax) ** 2 + (by - ay) ** 2):
        return 0
    return 1 if cr > 0 else -1


def first_crossing(p: Array, q: Array, tol: float) -> tuple[int, int] | None:
    """The first pair (lexicographic in the edge indices) of an edge of ``p`` and an edge of ``q`` whose ends lie
    on opposite sides of the other's line, each farther than ``tol`` from it (exact arithmetic)."""
    n, m = len(p), len(q)
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        for j in range(m):
            c, d = q[j], q[(j + 1) % m]
            if (_beyond(a, b, c, tol) * _beyond(a, b, d, tol) == -1
                    and _beyond(c, d, a, tol) * _beyond(c, d, b, tol) == -1):
                return i, j
    return None


def crossing_named(msg: str | None) -> tuple[int, int] | None:
    """The edge pair of a crossing message, None for any other message."""
    m = re.fullmatch(r"edge (\d+) of the first crosses edge (\d+) of the second", msg or "")
    return (int(m.group(1)), int(m.group(2))) if m else None


# ---------------------------------------------------------------- the edge test: no crossing, no vertex inside

SCALES = [1e-9, 1e-3, 1.0, 1e3, 1e9]


@pytest.mark.parametrize("s", SCALES)
def test_inscribed_diamond_overlaps_through_its_edges_at_every_scale(s: float) -> None:
    """A diamond inscribed in a square (its vertices on the square's edges, no edges crossing, no vertex inside)
    overlaps it, found by the diamond's edges through the square's interior, at every scale (tol = 1e-9 size),
    translated and turned a quarter (exact)."""
    for turn in (np.eye(2), np.array([[0.0, -1.0], [1.0, 0.0]])):
        sq, di = (SQ2 @ turn.T + 3.0) * s, (DIAMOND @ turn.T + 3.0) * s
        tol = 1e-9 * s
        for first, second, word in ((sq, di, "second"), (di, sq, "first")):
            msg = penetration(first, second, tol)
            m = re.fullmatch(rf"edge (\d) of the {word} passes through the interior of the (first|second)", msg or "")
            assert m, msg
            k = int(m.group(1))
            mid = 0.5 * (di[k] + di[(k + 1) % 4])
            assert convex_depth(sq, mid) == pytest.approx(0.5 * s)  # the named edge does pass through the inside


@pytest.mark.parametrize("s", [2.0**-30, 1.0, 2.0**30])
def test_inscribed_diamond_edge_depth_is_compared_strictly_with_tol(s: float) -> None:
    """The diamond's edge midpoints lie exactly s/2 deep in the square: tol = s/2 is contact, a tol just below
    is overlap (in both argument orders)."""
    sq, di = SQ2 * s, DIAMOND * s
    for first, second in ((sq, di), (di, sq)):
        assert penetration(first, second, 0.5 * s) is None
        assert penetration(first, second, 0.5 * s * (1 - 2.0**-20)) is not None


def test_rectangle_sharing_three_sides_reports_its_chord() -> None:
    """A rectangle inside a square sharing three of its sides overlaps it through its one chord (edge 2), and
    only that edge is named, in both argument orders."""
    assert penetration(RECT, SQ2, TOL) == "edge 2 of the first passes through the interior of the second"
    assert penetration(SQ2, RECT, TOL) == "edge 2 of the second passes through the interior of the first"


# ---------------------------------------------------------------- crossings

@pytest.mark.parametrize("s", SCALES)
def test_plus_sign_is_a_crossing_at_every_scale(s: float) -> None:
    """The two bars of a plus sign cross (no vertex of either inside the other); the pair named is the first
    pair crossing by more than tol (exact arithmetic), at every scale with tol = 1e-9 size, rotated."""
    for phi in (0.0, 0.3):
        h, v = (PLUS_H @ rot(phi).T) * s, (PLUS_V @ rot(phi).T) * s
        tol = 1e-9 * s
        for first, second in ((h, v), (v, h)):
            want = first_crossing(first, second, tol)
            assert want is not None
            assert crossing_named(penetration(first, second, tol)) == want


# a vertex of a triangle just outside the bottom edge of [0, 4]^2 (by e tol), its edge on to (5, 2) crossing the
# right edge: (0, 0) -> (4, 0) is crossed by more than tol only when e > 1
def _slanted(e: float, forward: bool) -> Array:
    a = [2.0, -e * TOL]
    return np.array([a, [5.0, 2.0], [4.5, 6.0]]) if forward else np.array([[5.0, -1.0], [5.0, 2.0], a])


def _poke(e: float) -> Array:
    """A triangle under the bottom edge of [0, 2]^2 whose apex pokes in by e tol."""
    return np.array([[0.5, -1.0], [1.5, -1.0], [1.0, e * TOL]])


T_TOUCH = np.array([[1.0, 2.0], [0.5, 1.0], [1.5, 1.0]])  # vertex 0 on the top edge of SQ2, the others inside

CROSS_CASES = [(_slanted(e, f), 4.0 * SQUARE) for e in (1.0, 1.5) for f in (True, False)] + [
    (_poke(e), SQ2) for e in (0.5, 1.0, 1.5)] + [(T_TOUCH, SQ2), (DIAMOND, SQ2), (RECT, SQ2), (PLUS_H, PLUS_V)]


@pytest.mark.parametrize("case", range(len(CROSS_CASES)))
def test_crossing_named_is_the_first_pair_crossing_by_more_than_tol(case: int) -> None:
    """A crossing is reported exactly when some edge pair crosses with all four ends more than tol from the other
    edge's line, and then it names the first such pair (exact arithmetic): an end exactly tol beyond, or a vertex
    touching the other's edge, makes no crossing (both argument orders)."""
    p, q = CROSS_CASES[case]
    for first, second in ((p, q), (q, p)):
        assert crossing_named(penetration(first, second, TOL)) == first_crossing(first, second, TOL)


@pytest.mark.parametrize("s", [2.0**-20, 1.0, 2.0**20])
def test_vertex_poking_in_by_tol_is_contact_and_by_more_is_penetration(s: float) -> None:
    """A triangle's apex poking into a square's edge by exactly tol (or less) is contact; by 1.5 tol it is
    penetration: the tolerance is strict on every side, in both argument orders and at every scale (2^k)."""
    sq = SQ2 * s
    for e, hit in ((0.5, False), (1.0, False), (1.5, True)):
        tri = _poke(e) * s
        for first, second in ((tri, sq), (sq, tri)):
            assert (penetration(first, second, TOL * s) is not None) == hit


def test_vertex_message_names_the_inside_vertex_of_a_nested_triangle() -> None:
    """A small triangle whose only vertex inside the square is vertex 2 (no edges crossing: the other two lie
    on the square's boundary); the message names vertex 2."""
    tri = np.array([[0.5, 0.0], [1.5, 0.0], [1.0, 1.0]])  # vertices 0 and 1 on the bottom edge of SQ2
    assert penetration(tri, SQ2, TOL) == "vertex 2 of the first lies inside the second"
    assert penetration(SQ2, tri, TOL) == "vertex 2 of the second lies inside the first"


# ---------------------------------------------------------------- coincident and collinear edges

@pytest.mark.parametrize("s", [2.0**-40, 1e-9, 1e-5, 1.0, 1e5, 2.0**40])
def test_identical_polygons_overlap_at_every_scale(s: float) -> None:
    """A polygon overlaps an identical copy (every edge coincides: only the collinear test can see it), at every
    scale with tol = 1e-9 size."""
    for poly in (SQUARE, np.array([[0.0, 0.0], [3.0, 0.0], [1.0, 2.0]]), DIAMOND):
        assert penetration(poly * s, poly * s, 1e-9 * s) is not None


def test_identical_squares_of_side_tol_touch_and_larger_overlap() -> None:
    """Identical squares of side tol (depth tol / 2) are contact; of side 4 tol (depth 2 tol) they overlap."""
    assert penetration(SQUARE * TOL, SQUARE * TOL, TOL) is None
    assert penetration(SQUARE * 4 * TOL, SQUARE * 4 * TOL, TOL) is not None


@pytest.mark.parametrize("k", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("sx", [1.0, -1.0])
@pytest.mark.parametrize("sy", [1.0, -1.0])
def test_squares_offset_diagonally_by_about_tol_overlap(k: float, sx: float, sy: float) -> None:
    """Unit squares offset by k tol in both axes (any diagonal direction) overlap by nearly their whole area:
    at k = 1 every vertex and edge sits exactly tol from the other's boundary, and the overlap is still found."""
    q = SQUARE + np.array([sx, sy]) * k * TOL
    assert clip_area(SQUARE, q) > 0.99
    assert penetration(SQUARE, q, TOL) is not None
    assert penetration(q, SQUARE, TOL) is not None


def test_integer_vertex_lists_give_the_verdicts_of_float_arrays() -> None:
    """Vertex lists of Python ints (coordinates 2^32, whose squares overflow 64-bit integers) give the same
    verdicts as float arrays: a square nested in a large one overlaps it, in both orders."""
    big = [[-2**32, -2**32], [2**32, -2**32], [2**32, 2**32], [-2**32, 2**32]]
    small = [[-2**20, -2**20], [2**20, -2**20], [2**20, 2**20], [-2**20, 2**20]]
    far = [[2**33, 2**33], [2**34, 2**33], [2**34, 2**34], [2**33, 2**34]]
    tol = 1e-6 * 2.0**33
    for p, q, hit in ((big, small, True), (small, big, True), (big, far, False), (far, big, False)):
        want = penetration(np.array(p, dtype=float), np.array(q, dtype=float), tol)
        assert (want is not None) == hit
        assert penetration(p, q, tol) == want  # type: ignore[arg-type]


# ---------------------------------------------------------------- _edge_inside: splitting edges at vertices

def test_edge_inside_splits_an_edge_at_the_other_polygons_vertices() -> None:
    """An edge from a corner of a rectangle through its opposite corner and beyond has its only piece inside
    between the two corners (the whole edge's midpoint lies outside): it is found, translated anywhere."""
    box = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]])
    tri = np.array([[0.0, 0.0], [10.0, 5.0], [-5.0, 5.0]])  # edge 0 through (0, 0) and (4, 2); the others outside
    for shift in ((0.0, 0.0), (1.0, 3.0), (-7.0, 2.5)):
        assert _edge_inside(tri + shift, box + shift, TOL) == 0
    # the piece inside is the last fifth of the edge, (0, 0) -> (2, 2), of an edge from (-8, -8)
    tri2 = np.array([[-8.0, -8.0], [2.0, 2.0], [-8.0, 2.0]])
    assert _edge_inside(tri2, SQ2, TOL) == 0
    # from (-4, -2) through (0, 0) and (4, 2) to (20, 10): the piece inside is the second of three
    tri3 = np.array([[-4.0, -2.0], [20.0, 10.0], [-5.0, 5.0]])
    assert _edge_inside(tri3, box, TOL) == 0


def test_edge_inside_starts_pieces_at_the_edge_ends() -> None:
    """An edge starting inside the square and leaving through its corner: the piece from its start to the corner
    is inside."""
    tri = np.array([[1.0, 1.0], [3.0, 3.0], [1.0, 3.0]])
    assert _edge_inside(tri, SQ2, TOL) == 0


@pytest.mark.parametrize(("k", "found"), [(0.5, True), (1.0, True), (2.0, False)])
def test_edge_inside_vertex_within_tol_of_the_line_splits_it(k: float, found: bool) -> None:
    """A vertex of the other polygon k tol off the edge's line splits the edge when k <= 1 (the piece before it
    is inside), not when k > 1 (the whole edge's midpoint is outside)."""
    tri = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 3.0]])  # edge 0 along y = 0, length 5
    q = np.array([[0.0, -1.0], [2.0, k * TOL], [0.0, 1.0]])
    assert (_edge_inside(tri, q, TOL) == 0) == found


@pytest.mark.parametrize(("f", "found"), [(1.5, True), (2.5, False)])
def test_edge_inside_piece_depth_threshold_on_a_thin_rhombus(f: float, found: bool) -> None:
    """An edge along the long diagonal of a thin rhombus (its ends at the rhombus's sharp vertices) is inside at
    depth 2h / sqrt(4 + h^2) at its midpoint: found for tol below that, not above; the rhombus's blunt vertices,
    h off the line, do not split it."""
    h = 0.5
    rhombus = np.array([[0.0, 0.0], [2.0, -h], [4.0, 0.0], [2.0, h]])
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0]])
    tol = f * h / math.hypot(2.0, h)  # the midpoint's depth is 2 h / hypot(2, h)
    assert convex_depth(rhombus, np.array([2.0, 0.0])) == pytest.approx(2 * h / math.hypot(2.0, h))
    assert (_edge_inside(tri, rhombus, tol) == 0) == found


@pytest.mark.parametrize("end", ["start", "end"])
def test_edge_inside_splits_at_a_vertex_within_tol_of_an_edge_end(end: str) -> None:
    """A vertex of the other polygon on the edge, less than tol from its start (or end), splits it: the piece
    beyond it has its midpoint deeper than tol, while the whole edge's midpoint is not."""
    s, h = 0.1, 1.0
    lo, hi = (s, 4.0) if end == "start" else (0.0, 4.0 - s)
    m = 0.5 * (lo + hi)
    rhombus = np.array([[lo, 0.0], [m, -h], [hi, 0.0], [m, h]])
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0]])
    deep_piece = convex_depth(rhombus, np.array([m, 0.0]))
    deep_whole = convex_depth(rhombus, np.array([2.0, 0.0]))
    tol = 0.5 * (deep_piece + deep_whole)
    assert s < tol and deep_whole < tol < deep_piece
    assert _edge_inside(tri, rhombus, tol) == 0


def test_edge_inside_edges_default_to_all_and_restrict_the_search() -> None:
    """Without ``edges`` every edge is searched (the rectangle's chord, edge 2, is found); with ``edges`` only
    those listed are (the chord alone: found; all but the chord, or none: nothing)."""
    assert _edge_inside(RECT, SQ2, TOL) == 2
    assert _edge_inside(RECT, SQ2, TOL, np.arange(4)) == 2
    assert _edge_inside(RECT, SQ2, TOL, np.array([2])) == 2
    assert _edge_inside(RECT, SQ2, TOL, np.array([0, 1, 3])) is None
    assert _edge_inside(RECT, SQ2, TOL, np.array([], dtype=np.intp)) is None


# ---------------------------------------------------------------- bounding-box shortcuts

def _box_reference(u: Array, w: Array, tol: float) -> tuple[list[int], list[int]]:
    """Edges and vertices of ``u`` meeting the bounding box of ``w`` grown by tol, by plain loops."""
    n = len(u)
    lo = [min(float(v[k]) for v in w) - tol for k in range(2)]
    hi = [max(float(v[k]) for v in w) + tol for k in range(2)]
    edges = [i for i in range(n) if all(min(u[i][k], u[(i + 1) % n][k]) <= hi[k]
                                        and max(u[i][k], u[(i + 1) % n][k]) >= lo[k] for k in range(2))]
    verts = [i for i in range(n) if all(lo[k] <= u[i][k] <= hi[k] for k in range(2))]
    return edges, verts


def test_bounding_box_selection_matches_its_definition_on_integer_grids() -> None:
    """_edges_near and _vertices_near select exactly the edges (vertices) of u meeting w's bounding box grown by
    tol, boundary included, on integer polygons where many boxes touch exactly (tol 0, 1/2, 1)."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        u = rng.integers(-4, 5, size=(int(rng.integers(3, 7)), 2)).astype(float)
        w = rng.integers(-2, 3, size=(int(rng.integers(3, 6)), 2)).astype(float) + rng.integers(-1, 2, size=2)
        w = w * np.array([1.0, float(rng.choice([1, 2]))])  # unequal extents in x and y
        for tol in (0.0, 0.5, 1.0):
            edges, verts = _box_reference(u, w, tol)
            assert _edges_near(u, w, tol).tolist() == edges
            assert _vertices_near(u, w, tol).tolist() == verts


# ---------------------------------------------------------------- depths

def test_depth_arrays_inverse_slopes_are_zero_on_horizontal_edges() -> None:
    """depth_arrays gives dx/dy per edge, 0 on horizontal edges (as documented), and 1/|d|^2."""
    poly = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [1.0, 3.0], [0.0, 3.0]])
    b = np.roll(poly, -1, axis=0)
    d = b - poly
    ax, ay, by, inv_slope, a, dd, inv_l2 = depth_arrays(poly, b, d)
    assert inv_slope.tolist() == [0.0, 0.0, -3.0, 0.0, 0.0]
    assert np.array_equal(ax, poly[:, 0]) and np.array_equal(ay, poly[:, 1]) and np.array_equal(by, b[:, 1])
    assert np.allclose(inv_l2, 1.0 / (d * d).sum(axis=1), rtol=1e-15)


def test_depth_sign_near_an_edge_follows_exact_geometry() -> None:
    """A point whose ray's crossing abscissa rounds onto it (within 1e-16 of a slanted edge, exactly on its inner
    side) is inside for the scalar, vectorized and simulator depths alike; points at exact boundary positions
    have depth 0."""
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [1.0, 3.0]])
    y = 0.4376884422110553
    x = 1.0 + (y - 3.0) * (1.0 / 3.0)  # the rounded crossing abscissa of the ray at height y on (1, 3) -> (0, 0)
    pt = np.array([x, y])
    assert 3 * Fraction(x) > Fraction(y)  # exactly right of the edge's line x = y / 3: inside
    assert point_depth(tri, pt) > 0
    assert points_depth(tri, pt[None, :])[0] > 0
    poly = Polygon(tri)
    assert deepest_inside(poly.depth_arrays, pt[None, :]) > 0
    assert deepest_inside_floats(poly, [pt.tolist()]) == deepest_inside(poly.depth_arrays, pt[None, :])
    for b in ([2.0, 0.0], [0.5, 1.5], [4.0, 0.0]):
        assert abs(point_depth(tri, np.array(b))) == 0.0
        assert abs(points_depth(tri, np.array([b]))[0]) == 0.0


@settings(**SETTINGS)
@given(convex_polygons(), st.integers(0, 2**31))
def test_depth_is_the_distance_to_the_boundary_in_convex_polygons(poly: Array, seed: int) -> None:
    """In a convex polygon the depth of an inside point is its smallest distance to an edge line (independent
    half-plane computation); outside points have negative depth; deepest_inside is max(0, points_depth) exactly,
    and the simulator's float version gives the same numbers."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1.6, 1.6, size=(12, 2))
    depth = points_depth(poly, pts)
    for pt, dv in zip(pts, depth, strict=True):
        ref = convex_depth(poly, pt)
        if ref > 1e-12:
            assert dv == pytest.approx(ref, abs=1e-12)
        elif ref < -1e-12:
            assert dv < 0
        assert point_depth(poly, pt) == pytest.approx(dv, abs=1e-12)
    p = Polygon(poly)
    assert deepest_inside(p.depth_arrays, pts) == max(0.0, float(depth.max()))
    assert deepest_inside_floats(p, pts.tolist()) == deepest_inside(p.depth_arrays, pts)


@settings(**SETTINGS)
@given(convex_polygons(), convex_polygons(), st.floats(-2, 2), st.floats(-2, 2), st.floats(-math.pi, math.pi),
       st.sampled_from([1e-6, 1.0, 1e6]))
def test_penetration_is_symmetric_and_invariant_under_rigid_motions_and_scaling(
        p: Array, q: Array, dx: float, dy: float, phi: float, s: float) -> None:
    """Overlap (clipped area clearly positive) or clear separation of random convex pairs is seen in both argument
    orders, after any rigid motion and scaling (tol = 1e-9 size)."""
    q = q + [dx, dy]
    area = clip_area(p, q)
    if 1e-12 < area < 1e-4:
        return
    R = rot(phi)
    for first, second in ((p, q), (q, p)):
        got = penetration((first @ R.T + 1.0) * s, (second @ R.T + 1.0) * s, 1e-9 * s)
        assert (got is not None) == (area > 1e-4)
