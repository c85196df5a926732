"""Polygon validity (synth.model.simple) against exact rational geometry, hand-built defects and rigid motions."""

from __future__ import annotations

import itertools
import re
from fractions import Fraction

import numpy as np
import pytest

from synth.model.simple import _close_vertex_pairs, _orient_sign, _segments_meet, polygon_defects, segments_intersect

TOL = 2.0**-20  # an exact binary fraction

Pt = tuple[float, float]


def exact_sign(a: Pt, b: Pt, c: Pt) -> int:
    """Sign of (b - a) x (c - a) in rational arithmetic."""
    ax, ay, bx, by, cx, cy = (Fraction(v) for v in (*a, *b, *c))
    d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return (d > 0) - (d < 0)


def exact_meet(p: Pt, q: Pt, r: Pt, s: Pt) -> bool:
    """Whether closed segments pq and rs share a point: parametric solution in rationals (collinear: overlap of
    the parameter intervals)."""
    P, Q, R, S = ((Fraction(x), Fraction(y)) for x, y in (p, q, r, s))
    d1 = (Q[0] - P[0], Q[1] - P[1])
    d2 = (S[0] - R[0], S[1] - R[1])
    w = (R[0] - P[0], R[1] - P[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if den != 0:
        t = (w[0] * d2[1] - w[1] * d2[0]) / den
        u = (w[0] * d1[1] - w[1] * d1[0]) / den
        return 0 <= t <= 1 and 0 <= u <= 1
    if w[0] * d1[1] - w[1] * d1[0] != 0:
        return False
    n2 = d1[0] ** 2 + d1[1] ** 2
    t0 = (w[0] * d1[0] + w[1] * d1[1]) / n2
    t1 = ((S[0] - P[0]) * d1[0] + (S[1] - P[1]) * d1[1]) / n2
    return max(min(t0, t1), Fraction(0)) <= min(max(t0, t1), Fraction(1))


# ---------------------------------------------------------------- orientation


def test_orient_sign_is_exactly_plus_minus_one_or_zero() -> None:
    """The orientation of a left turn is 1, of a right turn -1, of three collinear points 0 (the documented values)."""
    assert _orient_sign(0.0, 0.0, 1.0, 0.0, 0.0, 1.0) == 1
    assert _orient_sign(0.0, 0.0, 1.0, 0.0, 0.0, -1.0) == -1
    assert _orient_sign(0.0, 0.0, 1.0, 1.0, 2.0, 2.0) == 0
    assert _orient_sign(0.5, 0.25, 1.5, 1.0, 3.5, 2.5) == 0  # collinear with nonzero products


def test_orient_sign_matches_rationals_on_near_collinear_points() -> None:
    """For c computed in floats on the line ab (so off it by rounding, or exactly on it), the sign equals the exact
    rational sign, whichever branch decides it."""
    rng = np.random.default_rng(11)
    for _ in range(3000):
        a = tuple(rng.uniform(-1, 1, 2) * 10.0 ** rng.integers(-3, 4))
        b = tuple(rng.uniform(-1, 1, 2) * 10.0 ** rng.integers(-3, 4))
        t = float(rng.uniform(-2, 3))
        c = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
        for x, y, z in ((a, b, c), (b, c, a), (c, a, b), (b, a, c)):
            assert _orient_sign(*x, *y, *z) == exact_sign(x, y, z)


@pytest.mark.parametrize("scale", [1e-170, 2.0**-560, 1e-300, 1.0])
def test_orient_sign_of_tiny_right_triangles_is_exact(scale: float) -> None:
    """Right triangles with legs so short that the products underflow (to 0 or subnormals) still get the exact
    orientation, in every vertex order; degenerate triples (a repeated point) get 0."""
    o, e1, e2, e3 = (0.0, 0.0), (scale, 0.0), (0.0, scale), (scale, scale)
    for tri in ((o, e1, e2), (o, e1, e3), (e1, e2, e3), (o, e2, e3)):
        for x, y, z in itertools.permutations(tri):
            assert _orient_sign(*x, *y, *z) == exact_sign(x, y, z)
    for x, y in itertools.permutations((o, e1, e2, e3), 2):
        assert _orient_sign(*x, *x, *y) == 0
        assert _orient_sign(*x, *y, *y) == 0


# ---------------------------------------------------------------- exact segment meeting


def test_segments_meet_matches_rational_parametric_solution() -> None:
    """On random segments with small-integer ends (many collinear, touching, overlapping, vertical), the exact
    meeting test equals the rational parametric solution, in all eight orderings."""
    rng = np.random.default_rng(5)
    for _ in range(1500):
        p, q, r, s = (tuple(float(c) for c in rng.integers(0, 4, 2)) for _ in range(4))
        if p == q or r == s:
            continue
        want = exact_meet(p, q, r, s)
        for (a, b), (c, d) in itertools.product(((p, q), (q, p)), ((r, s), (s, r))):
            assert _segments_meet(a, b, c, d) == want
            assert _segments_meet(c, d, a, b) == want


# ---------------------------------------------------------------- segments_intersect with a tolerance


def _orders4(a: Pt, b: Pt, c: Pt, d: Pt) -> list[tuple[np.ndarray, ...]]:
    out = []
    for (p, q), (r, s) in itertools.product(((a, b), (b, a)), ((c, d), (d, c))):
        out += [tuple(np.array(z) for z in (p, q, r, s)), tuple(np.array(z) for z in (r, s, p, q))]
    return out


def test_segment_whose_line_crosses_but_which_stops_short_does_not_intersect() -> None:
    """A segment above the middle of another, whose line (but not itself) crosses it, is disjoint; a genuine X
    intersects (all orderings)."""
    for args in _orders4((0.0, 0.0), (2.0, 0.0), (1.0, 1.0), (1.0, 2.0)):
        assert not segments_intersect(*args, TOL)
    for args in _orders4((0.0, 0.0), (2.0, 2.0), (0.0, 2.0), (2.0, 0.0)):
        assert segments_intersect(*args, TOL)


@pytest.mark.parametrize(("e", "meets"), [(0.0, True), (0.5, True), (1.0, True), (1.5, False), (3.0, False)])
def test_segments_within_tol_count_as_intersecting(e: float, meets: bool) -> None:
    """Segments e tol apart intersect exactly when e <= 1: collinear with a gap beyond either end, and a T whose
    stem stops e tol short of the bar (exact binary coordinates; all orderings)."""
    g = e * TOL
    cases = [
        ((0.0, 0.0), (2.0, 0.0), (2.0 + g, 0.0), (3.0, 0.0)),  # gap beyond b, collinear
        ((0.0, 0.0), (2.0, 0.0), (-1.0, 0.0), (-g, 0.0)),  # gap before a, collinear
        ((0.0, 0.0), (2.0, 0.0), (1.0, g), (1.0, 1.0)),  # T, stem above
        ((0.0, 0.0), (2.0, 0.0), (2.0 + g, 1.0), (2.0 + g, -1.0)),  # bar beyond the end, perpendicular
    ]
    for a, b, c, d in cases:
        for args in _orders4(a, b, c, d):
            assert segments_intersect(*args, TOL) == meets


def _seg_dist(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """Euclidean distance between two segments (zero when they cross), from the endpoint-to-segment distances."""
    if exact_meet(tuple(a), tuple(b), tuple(c), tuple(d)):  # type: ignore[arg-type]
        return 0.0

    def pd(p: np.ndarray, u: np.ndarray, v: np.ndarray) -> float:
        w = v - u
        t = min(1.0, max(0.0, float((p - u) @ w) / float(w @ w)))
        return float(np.hypot(*(p - u - t * w)))

    return min(pd(a, c, d), pd(b, c, d), pd(c, a, b), pd(d, a, b))


def test_segments_intersect_by_euclidean_distance_away_from_the_corners() -> None:
    """Random segments closer than tol intersect; farther than sqrt(2) tol (the corner of the tolerance box) they
    do not."""
    rng = np.random.default_rng(8)
    tol = 0.1
    for _ in range(1500):
        a, b, c, d = (rng.uniform(0, 1, 2) for _ in range(4))
        dist = _seg_dist(a, b, c, d)
        if dist < 0.999 * tol:
            assert segments_intersect(a, b, c, d, tol)
        elif dist > 1.415 * tol:
            assert not segments_intersect(a, b, c, d, tol)


def test_end_within_tol_of_a_segment_near_its_end_intersects() -> None:
    """An end 0.95 tol above a segment just inside its first end (distance 0.95 tol), the other segment leaving
    along the line from that end, intersects; lifted to 1.2 tol it does not."""
    for h, want in ((0.95, True), (1.2, False)):
        c = np.array([0.4 * TOL, h * TOL])
        d = c + np.array([0.4, 0.95])
        for args in _orders4((0.0, 0.0), (2.0, 0.0), tuple(c), tuple(d)):  # type: ignore[arg-type]
            assert segments_intersect(*args, TOL) == want


# ---------------------------------------------------------------- repeated vertices


def _brute_pairs(v: np.ndarray, tol: float) -> list[tuple[int, int]]:
    n = len(v)
    out = []
    for i, j in itertools.combinations(range(n), 2):
        if j - i == 1 or (i == 0 and j == n - 1):
            continue
        dx, dy = Fraction(v[j][0]) - Fraction(v[i][0]), Fraction(v[j][1]) - Fraction(v[i][1])
        if dx * dx + dy * dy <= Fraction(tol) ** 2:
            out.append((i, j))
    return out


@pytest.mark.parametrize("tol", [0.25, 1.0, 0.0])
def test_close_vertex_pairs_equal_all_pairs_search(tol: float) -> None:
    """The grid-bucketed search finds exactly the non-adjacent pairs within tol (exact rationals, ties included) on
    random points of a quarter grid, and exact duplicates only when tol is 0."""
    rng = np.random.default_rng(2)
    for _ in range(150):
        n = int(rng.integers(3, 12))
        v = rng.integers(0, 12, (n, 2)) / 4.0
        assert _close_vertex_pairs(v, tol) == _brute_pairs(v, tol)


SQUARE = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]


@pytest.mark.parametrize("tol", [0.0, -1.0, float("nan"), 0.0625])
def test_valid_square_has_no_defects_for_any_tolerance(tol: float) -> None:
    """A square of side 4 is valid with tol 0, negative or nan (all mean 0) or small, and emits no warnings."""
    assert polygon_defects(np.array(SQUARE), tol) == []


@pytest.mark.parametrize("tol", [0.0, -1.0, float("nan")])
def test_zero_negative_or_nan_tol_still_finds_exact_duplicates(tol: float) -> None:
    """With tol 0 (or negative or nan, meaning 0) a vertex listed twice in a row is a zero-length edge, and one
    listed again later is a repeated vertex: exactly one message, naming the vertices."""
    assert polygon_defects(np.array([*SQUARE[:2], SQUARE[1], *SQUARE[2:]]), tol) == [
        "vertices 1 and 2 coincide (zero-length edge 1)"]
    bow = [(0.0, 0.0), (4.0, 0.0), (2.0, 2.0), (4.0, 4.0), (0.0, 4.0), (2.0, 2.0)]
    assert polygon_defects(np.array(bow), tol) == ["vertices 2 and 5 are repeated"]


def test_closing_vertex_repeated_is_one_zero_length_edge() -> None:
    """A closed polyline (first vertex repeated at the end) is reported as the zero-length closing edge only; a
    repeat of vertex 0 elsewhere is a repeated pair (0, j)."""
    tol = 1e-6
    for k in range(4, 8):  # n = k + 1 vertices
        ring = [(4.0 * np.cos(2 * np.pi * i / k), 4.0 * np.sin(2 * np.pi * i / k)) for i in range(k)]
        v = np.array([*ring, ring[0]])
        assert polygon_defects(v, tol) == [f"vertices {k} and 0 coincide (zero-length edge {k})"]
        assert polygon_defects(v, 0.0) == [f"vertices {k} and 0 coincide (zero-length edge {k})"]
        near = np.array([*ring[:3], (ring[0][0] + 0.5 * tol, ring[0][1]), *ring[3:]])  # vertex 3 near vertex 0
        assert polygon_defects(near, tol) == ["vertices 0 and 3 are repeated"]
        twin = np.array([*ring[: k - 1], (ring[0][0], ring[0][1] + 0.5 * tol), ring[k - 1]])  # n-2 near 0
        assert polygon_defects(twin, tol) == [f"vertices 0 and {k - 1} are repeated"]


@pytest.mark.parametrize(("e", "short"), [(0.5, True), (1.0, True), (1.5, False)])
def test_consecutive_vertices_within_tol_are_a_zero_length_edge(e: float, short: bool) -> None:
    """Consecutive vertices e tol apart are a zero-length edge exactly when e <= 1 (exact binary coordinates)."""
    v = np.array([(0.0, 0.0), (4.0, 0.0), (4.0 + e * TOL, 0.0), (4.0, 4.0), (0.0, 4.0)])
    msgs = polygon_defects(v, TOL)
    assert ("vertices 1 and 2 coincide (zero-length edge 1)" in msgs) == short


@pytest.mark.parametrize(("e", "repeated"), [(0.5, True), (1.0, True), (1.5, False)])
def test_non_adjacent_vertices_within_tol_are_repeated(e: float, repeated: bool) -> None:
    """Two non-adjacent vertices e tol apart (a pinched hourglass waist) are repeated exactly when e <= 1."""
    v = np.array([(0.0, 0.0), (4.0, 0.0), (2.0, 2.0), (4.0, 4.0), (0.0, 4.0), (2.0 + e * TOL, 2.0)])
    msgs = polygon_defects(v, TOL)
    assert (msgs == ["vertices 2 and 5 are repeated"]) == repeated
    if not repeated:
        assert msgs and "intersect" in msgs[0]


def test_near_duplicates_found_far_from_the_origin() -> None:
    """Translating a polygon with two non-adjacent vertices tol apart by (-2^52, 2^52) tol and nearby integer shifts
    (integer coordinates, exact) does not change the verdict."""
    tol = 1.0
    base = [(0.0, 0.0), (40.0, 0.0), (20.0, 20.0), (40.0, 40.0), (0.0, 40.0), (20.0, 21.0)]
    for ox, oy in ((0.0, 0.0), (-(2.0**52), 2.0**52), (2.0**52, -(2.0**52)), (2.0**52 + 1, 2.0**52 + 3)):
        for sx, sy in itertools.product(range(4), range(4)):
            v = np.array([(x + ox + sx, y + oy + sy) for x, y in base])
            assert polygon_defects(v, tol) == ["vertices 2 and 5 are repeated"]


# ---------------------------------------------------------------- self-intersection


def test_integer_vertices_are_read_as_floats() -> None:
    """Integer input (int64 array) far from overflow in floats but not in int64 products gives the same verdict
    as the same floats: a valid square of side 4e10, and its clockwise version."""
    s = 4 * 10**10
    sq = [[0, 0], [s, 0], [s, s], [0, s]]
    assert polygon_defects(np.array(sq), 1.0) == []
    assert polygon_defects(sq, 1.0) == []
    assert polygon_defects(np.array(sq[::-1]), 1.0) == ["the vertices are clockwise; list them counter-clockwise"]


def _edge_pair(msg: str) -> tuple[int, int]:
    m = re.fullmatch(r"edges (\d+) and (\d+) intersect \(the polygon is self-intersecting\)", msg)
    assert m is not None, msg
    return int(m.group(1)), int(m.group(2))


def _rot90(v: list[Pt], k: int) -> list[Pt]:
    out = v
    for _ in range(k):
        out = [(-y, x) for x, y in out]
    return out


def test_bow_tie_names_its_crossing_edges_in_every_rotation_and_motion() -> None:
    """A bow-tie's only crossing pair of edges is named, smaller index first, for every cyclic relabelling, both
    orientations and the four exact quarter turns."""
    bow: list[Pt] = [(0.0, 0.0), (4.0, 4.0), (4.0, 0.0), (0.0, 4.0)]  # edges 0 and 2 cross
    for k, rev, q in itertools.product(range(4), (False, True), range(4)):
        v = _rot90(bow, q)
        idx = list(range(4))
        if rev:
            idx = idx[::-1]
        idx = idx[k:] + idx[:k]
        w = [v[i] for i in idx]
        msgs = polygon_defects(np.array(w), TOL)
        assert len(msgs) == 1
        i, j = _edge_pair(msgs[0])
        assert i < j
        e_i = (w[i], w[(i + 1) % 4])
        e_j = (w[j], w[(j + 1) % 4])
        assert exact_meet(*e_i, *e_j) and (j - i) % 4 == 2


def _comb(h: float) -> list[Pt]:
    """A seven-gon whose vertex 4 dips to height h above edge 0 (not one of its edges)."""
    return [(0.0, 0.0), (4.0, 0.0), (4.0, 2.0), (3.0, 2.0), (2.0, h), (1.0, 2.0), (0.0, 2.0)]


@pytest.mark.parametrize(("e", "bad"), [(0.0, True), (0.5, True), (1.0, True), (1.5, False), (4.0, False)])
@pytest.mark.parametrize("q", [0, 1, 2, 3])
def test_vertex_within_tol_of_a_non_incident_edge_is_an_intersection(e: float, bad: bool, q: int) -> None:
    """A vertex e tol from an axis-parallel edge it does not belong to makes the polygon self-intersecting exactly
    when e <= 1, in all four quarter-turned copies; the message names that edge and one of the vertex's edges."""
    msgs = polygon_defects(np.array(_rot90(_comb(e * TOL), q)), TOL)
    if bad:
        assert len(msgs) == 1
        assert _edge_pair(msgs[0]) in ((0, 3), (0, 4))
    else:
        assert msgs == []


@pytest.mark.parametrize("q", [0, 1, 2, 3])
@pytest.mark.parametrize("e", [0.5, 1.0])
def test_vertex_near_the_edge_after_next_is_named_with_its_own_edge(q: int, e: float) -> None:
    """Vertex 3 of a quadrilateral e tol above edge 0, which shares vertex 0 with the vertex's edge 3: the only
    non-adjacent pair touching the defect is edges 0 and 2."""
    v = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (1.0, e * TOL)]
    assert polygon_defects(np.array(_rot90(v, q)), TOL) == [
        "edges 0 and 2 intersect (the polygon is self-intersecting)"]


def _brute_defect(w: list[Pt]) -> bool:
    n = len(w)
    return any(exact_meet(w[i], w[(i + 1) % n], w[j], w[(j + 1) % n])
               for i, j in itertools.combinations(range(n), 2) if (j - i) % n not in (1, n - 1))


def test_sweep_agrees_with_all_pairs_on_random_small_integer_polygons() -> None:
    """On random polygons with distinct vertices of a 5 x 5 integer grid (crossings, touchings, overlaps, spikes),
    tol 0: a self-intersection is reported iff some two non-adjacent edges share a point, and the named edges do."""
    rng = np.random.default_rng(17)
    checked = 0
    for _ in range(1500):
        n = int(rng.integers(4, 8))
        w = [tuple(float(c) for c in p) for p in rng.integers(0, 5, (n, 2))]
        if len(set(w)) < n:
            continue
        checked += 1
        msgs = polygon_defects(np.array(w), 0.0)
        bad = _brute_defect(w)  # type: ignore[arg-type]
        hit = bool(msgs) and "intersect" in msgs[0]
        assert hit == bad, (w, msgs)
        if hit:
            i, j = _edge_pair(msgs[0])
            assert i < j and (j - i) % n not in (1, n - 1)
            assert exact_meet(w[i], w[(i + 1) % n], w[j], w[(j + 1) % n])  # type: ignore[arg-type]
    assert checked > 500


# ---------------------------------------------------------------- area and orientation


@pytest.mark.parametrize(("e", "flat"), [(0.5, True), (1.0, True), (2.0, False)])
@pytest.mark.parametrize("offset", [(0.0, 0.0), (1e3, 0.0), (0.0, 1e3), (1e3, -1e3), (-1e3, 1e3)])
def test_zero_area_threshold_is_tol_times_diameter_and_translation_invariant(
        e: float, flat: bool, offset: tuple[float, float]) -> None:
    """A triangle of base 1 (its diameter) and height e tol has twice-area e tol: zero area exactly when e <= 1,
    wherever it is translated (dyadic offsets, exact)."""
    ox, oy = offset
    v = np.array([(ox, oy), (ox + 1.0, oy), (ox + 0.5, oy + e * TOL)])
    assert polygon_defects(v, TOL) == (["the polygon has zero area (all vertices collinear)"] if flat else [])
    assert polygon_defects(v[::-1], TOL) == (
        ["the polygon has zero area (all vertices collinear)"] if flat
        else ["the vertices are clockwise; list them counter-clockwise"])
