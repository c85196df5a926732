"""Tests of polygons: mass properties against independent computations, defects, overlap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from synth import Polygon, contact_geometry
from synth.model.overlap import penetration
from synth.model.simple import polygon_defects

from ..strategies import SETTINGS, Scenario, convex_vertices, move, rot, scenarios


@st.composite
def convex_polygons(draw: st.DrawFn) -> np.ndarray:
    """A random CCW convex polygon, anywhere near the origin."""
    return convex_vertices(draw)


def heron(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Triangle area from its side lengths (Heron's formula)."""
    la, lb, lc = (float(np.linalg.norm(u)) for u in (b - c, c - a, a - b))
    s = 0.5 * (la + lb + lc)
    return math.sqrt(max(0.0, s * (s - la) * (s - lb) * (s - lc)))


def fan(v: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Fan triangulation of a convex polygon from vertex 0."""
    return [(v[0], v[k], v[k + 1]) for k in range(1, len(v) - 1)]


def inside(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test, vectorized over ``pts`` (shape (m, 2))."""
    x, y = pts[:, 0], pts[:, 1]
    result = np.zeros(len(pts), dtype=bool)
    for k in range(len(poly)):
        (x0, y0), (x1, y1) = poly[k], poly[(k + 1) % len(poly)]
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        result ^= crosses & (x < xint)
    return result


def clip_area(p: np.ndarray, q: np.ndarray) -> float:
    """Area of the intersection of two convex CCW polygons (Sutherland-Hodgman clipping)."""
    out = [np.asarray(v, dtype=float) for v in p]
    for k in range(len(q)):
        a, b = q[k], q[(k + 1) % len(q)]
        side = [float((b[0] - a[0]) * (v[1] - a[1]) - (b[1] - a[1]) * (v[0] - a[0])) for v in out]
        new: list[np.ndarray] = []
        for i in range(len(out)):
            j = (i + 1) % len(out)
            if side[i] >= 0:
                new.append(out[i])
            if (side[i] >= 0) != (side[j] >= 0):
                t = side[i] / (side[i] - side[j])
                new.append(out[i] + t * (out[j] - out[i]))
        out = new
        if len(out) < 3:
            return 0.0
    v = np.array(out)
    return 0.5 * abs(float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])))


@settings(**SETTINGS)
@given(convex_polygons())
def test_area_and_centroid_match_triangulation(v: np.ndarray) -> None:
    """Area and centroid equal the Heron-area-weighted sums over a fan triangulation."""
    P = Polygon(v)
    tris = fan(v)
    areas = np.array([heron(*t) for t in tris])
    cents = np.array([(a + b + c) / 3 for a, b, c in tris])
    assert P.area == pytest.approx(float(areas.sum()), rel=1e-9)
    assert P.signed_area > 0
    np.testing.assert_allclose(P.centroid, areas @ cents / areas.sum(), atol=1e-9)


@settings(**SETTINGS)
@given(convex_polygons())
def test_radius_of_gyration_by_parallel_axis_theorem(v: np.ndarray) -> None:
    """rho^2 = sum over triangles of (A (a^2 + b^2 + c^2) / 36 + A |centroid|^2) / area (parallel-axis theorem)."""
    P = Polygon(v)
    total = 0.0
    area = 0.0
    for a, b, c in fan(v):
        A = heron(a, b, c)
        sides2 = sum(float(np.dot(u, u)) for u in (b - c, c - a, a - b))
        g = (a + b + c) / 3
        total += A * sides2 / 36 + A * float(g @ g)
        area += A
    assert P.polar_moment == pytest.approx(total, rel=1e-9)
    assert P.radius_of_gyration == pytest.approx(math.sqrt(total / area), rel=1e-9)


@settings(**SETTINGS)
@given(st.floats(0.1, 3), st.floats(0.1, 3), st.floats(-2, 2), st.floats(-2, 2), st.floats(-math.pi, math.pi))
def test_rectangle_closed_form(w: float, h: float, cx: float, cy: float, tilt: float) -> None:
    """Tilted w x h rectangle centred at (cx, cy): area wh, centroid (cx, cy), rho^2 = (w^2+h^2)/12 + cx^2 + cy^2."""
    box = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]) @ rot(tilt).T + [cx, cy]
    P = Polygon(box)
    assert P.area == pytest.approx(w * h, rel=1e-12)
    np.testing.assert_allclose(P.centroid, [cx, cy], atol=1e-12)
    assert P.radius_of_gyration ** 2 == pytest.approx((w * w + h * h) / 12 + cx * cx + cy * cy, rel=1e-10)


@settings(**SETTINGS)
@given(st.floats(0.1, 3), st.floats(0.1, 3))
def test_right_triangle_closed_form(a: float, b: float) -> None:
    """Triangle (0,0), (a,0), (0,b): area ab/2, centroid (a/3, b/3), rho^2 about the corner = (a^2 + b^2)/6."""
    P = Polygon(np.array([[0.0, 0.0], [a, 0.0], [0.0, b]]))
    assert P.area == pytest.approx(a * b / 2, rel=1e-12)
    np.testing.assert_allclose(P.centroid, [a / 3, b / 3], atol=1e-12)
    assert P.radius_of_gyration ** 2 == pytest.approx((a * a + b * b) / 6, rel=1e-12)


@pytest.mark.parametrize("shape", ["L", "star"])
def test_mass_properties_monte_carlo(shape: str) -> None:
    """Area, centroid and rho of non-convex polygons agree with a fixed-seed Monte Carlo estimate (within 5 sigma)."""
    if shape == "L":
        v = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 2.5], [0.0, 2.5]]) + [-0.7, 0.2]
    else:
        ang = np.linspace(0, 2 * math.pi, 10, endpoint=False)
        rad = np.where(np.arange(10) % 2 == 0, 1.5, 0.6)
        v = np.column_stack((rad * np.cos(ang), rad * np.sin(ang))) + [0.3, -0.4]
    rng = np.random.default_rng(20240611)
    lo, hi = v.min(axis=0), v.max(axis=0)
    n = 400_000
    pts = lo + (hi - lo) * rng.random((n, 2))
    m = inside(v, pts)
    box = float(np.prod(hi - lo))
    frac = m.mean()
    P = Polygon(v)
    assert P.area == pytest.approx(box * frac, abs=5 * box * math.sqrt(frac * (1 - frac) / n))
    inner = pts[m]
    se = 5 * inner.std(axis=0) / math.sqrt(len(inner))
    assert np.all(np.abs(P.centroid - inner.mean(axis=0)) < se)
    r2 = np.sum(inner**2, axis=1)
    assert P.radius_of_gyration**2 == pytest.approx(r2.mean(), abs=5 * r2.std() / math.sqrt(len(inner)))


@settings(**SETTINGS)
@given(convex_polygons())
def test_clockwise_list_gives_same_mass_properties(v: np.ndarray) -> None:
    """Listing the vertices clockwise flips the signed area only: area, centroid and rho are unchanged."""
    P, Q = Polygon(v), Polygon(v[::-1])
    assert Q.signed_area == pytest.approx(-P.signed_area)
    assert Q.area == pytest.approx(P.area)
    np.testing.assert_allclose(Q.centroid, P.centroid, atol=1e-12)
    assert Q.radius_of_gyration == pytest.approx(P.radius_of_gyration)


@settings(**SETTINGS)
@given(convex_polygons(), st.floats(-2, 2), st.floats(-2, 2), st.floats(-math.pi, math.pi))
def test_edges_normals_and_transform(v: np.ndarray, x: float, y: float, phi: float) -> None:
    """Edge k joins vertex k to k+1; its normal is unit and outward (others behind it); transformed = p + R v."""
    P = Polygon(v)
    for k in range(P.n):
        a, b = P.edge(k)
        np.testing.assert_array_equal(b, v[(k + 1) % len(v)])
        nrm = P.edge_normal(k)
        assert float(np.linalg.norm(nrm)) == pytest.approx(1.0)
        assert abs(float(nrm @ (b - a))) < 1e-12
        others = np.delete(v, [k, (k + 1) % len(v)], axis=0)
        assert np.all((others - a) @ nrm < 0)
    w = P.transformed(x, y, phi)
    np.testing.assert_allclose(w, np.array([move(u, x, y, phi) for u in v]), atol=1e-12)


def test_diameter() -> None:
    """The diameter of a 3 x 4 rectangle is its diagonal, 5."""
    assert Polygon(np.array([[0, 0], [3, 0], [3, 4], [0, 4]])).diameter == pytest.approx(5.0)


# ---------------------------------------------------------------- defects

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@settings(**SETTINGS)
@given(convex_polygons())
def test_random_convex_polygons_have_no_defects_and_reversed_are_clockwise(v: np.ndarray) -> None:
    """A CCW convex polygon is valid; the same list reversed is reported clockwise."""
    assert polygon_defects(v, 1e-9) == []
    d = polygon_defects(v[::-1], 1e-9)
    assert len(d) == 1 and "clockwise" in d[0]


@pytest.mark.parametrize(("vertices", "words"), [
    (SQUARE[::-1], "clockwise"),
    (np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]), "intersect"),  # bow-tie
    (np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), "coincide"),  # repeated adjacent
    (np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0]]), "repeated"),  # pinched
    (np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), "zero area"),
    (np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, -1.0], [0.0, 2.0]]), "intersect"),
])
def test_polygon_defects_detected(vertices: np.ndarray, words: str) -> None:
    """polygon_defects reports clockwise order, bow-ties, repeated vertices and collinear lists."""
    d = polygon_defects(vertices, 1e-9)
    assert d, "expected a defect"
    assert any(words in s for s in d), d


def test_nonconvex_simple_polygon_is_valid() -> None:
    """A simple non-convex CCW polygon (an L) has no defects."""
    L = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 2.5], [0.0, 2.5]])
    assert polygon_defects(L, 1e-9) == []


# ---------------------------------------------------------------- overlap

@settings(**SETTINGS)
@given(scenarios(n_contacts=1), st.floats(1e-3, 0.1))
def test_penetration_touching_is_not_overlap_but_pushing_in_is(sc: Scenario, depth: float) -> None:
    """Polygons touching at a basic contact do not overlap; pushing the mobile one along -n by any depth > tol does."""
    p = sc.problem
    g = contact_geometry(p, p.contacts[0])
    fixed = p.fixed[p.contacts[0].fixed].vertices
    touching = p.mobile.transformed(p.start.x, p.start.y, p.start.phi)
    assert penetration(touching, fixed, p.tol) is None
    assert penetration(fixed, touching, p.tol) is None
    pushed = touching - depth * g.n
    assert penetration(pushed, fixed, p.tol) is not None
    assert penetration(touching + depth * g.n, fixed, p.tol) is None


@settings(**SETTINGS)
@given(convex_polygons(), convex_polygons(), st.floats(-2, 2), st.floats(-2, 2))
def test_penetration_agrees_with_clipped_overlap_area(p: np.ndarray, q: np.ndarray, dx: float, dy: float) -> None:
    """For random convex pairs, penetration() reports overlap exactly when the clipped intersection area is positive."""
    q = q + [dx, dy]
    area = clip_area(p, q)
    if area > 1e-6:
        assert penetration(p, q, 1e-9) is not None
    elif area == 0.0:
        assert penetration(p, q, 1e-9) is None


@settings(**SETTINGS)
@given(*[st.integers(0, 4)] * 8)
def test_penetration_of_grid_rectangles(a0: int, a1: int, b0: int, b1: int, c0: int, c1: int, d0: int, d1: int) -> None:
    """Grid rectangles (many collinear, coincident edges) overlap iff their exact intersection area is positive."""
    assume(a0 != a1 and b0 != b1 and c0 != c1 and d0 != d1)
    (x0, x1), (y0, y1), (u0, u1), (v0, v1) = sorted((a0, a1)), sorted((b0, b1)), sorted((c0, c1)), sorted((d0, d1))
    R1 = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
    R2 = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]], dtype=float)
    area = max(0, min(x1, u1) - max(x0, u0)) * max(0, min(y1, v1) - max(y0, v0))
    assert (penetration(R1, R2, 1e-9) is not None) == (area > 0)
    assert (penetration(R2, R1, 1e-9) is not None) == (area > 0)


@pytest.mark.parametrize(("offset", "overlap"), [
    ((0.5, 0.0), True),  # aligned half overlap: no proper crossing and no vertex strictly inside
    ((0.0, 0.0), True),  # identical squares
    ((1.0, 0.0), False),  # shared edge
    ((0.5, 1.0), False),  # partially shared edge
    ((1.0, 1.0), False),  # shared corner
    ((0.25, 0.25), True),
    ((2.0, 0.0), False),
])
def test_penetration_of_unit_squares(offset: tuple[float, float], overlap: bool) -> None:
    """Unit squares: aligned and coincident overlaps are found; shared edges and corners are touching."""
    assert (penetration(SQUARE, SQUARE + offset, 1e-9) is not None) == overlap


def test_penetration_containment() -> None:
    """A polygon strictly inside another overlaps it (no edges cross)."""
    small = 0.25 * SQUARE + 0.3
    assert penetration(SQUARE, small, 1e-9) is not None
    assert penetration(small, SQUARE, 1e-9) is not None


U_SHAPE = np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [0.5, 1.0], [0.5, 0.0], [-0.5, 0.0], [-0.5, 1.0],
                    [-2.0, 1.0]])  # a hole: non-convex, with horizontal and vertical edges


@settings(**SETTINGS)
@given(st.integers(0, 2**31), st.booleans())
def test_vectorized_depths_equal_the_scalar_point_depth(seed, u_shape):
    """points_depth and deepest_inside agree with the loop implementation point_depth on random convex
    polygons and on a U-shaped hole (horizontal edges; points on vertex heights and on the boundary), and
    to_frame inverts the rigid placement used by Polygon.transformed."""
    from synth.model.overlap import deepest_inside, point_depth, points_depth
    from synth.model.polygon import to_frame

    rng = np.random.default_rng(seed)
    if u_shape:
        poly = Polygon(U_SHAPE)
    else:
        ang = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 8)))
        poly = Polygon(np.column_stack((np.cos(ang), np.sin(ang))) * rng.uniform(0.5, 2.0))
        assume(not polygon_defects(poly.vertices, 1e-6))
    k = int(rng.integers(1, 9))
    pts = rng.uniform(-2.5, 2.5, size=(k, 2))
    pts[: k // 2, 1] = rng.choice(poly.vertices[:, 1], k // 2)  # at vertex heights (ray through a vertex)
    expected = np.array([point_depth(poly.vertices, q) for q in pts])
    assert np.allclose(points_depth(poly.vertices, pts), expected, atol=1e-12)
    assert deepest_inside(poly.depth_arrays, pts) == pytest.approx(max(0.0, float(expected.max())), abs=1e-12)
    x, y, phi = rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-np.pi, np.pi)
    assert np.allclose(to_frame(poly.transformed(x, y, phi), x, y, phi), poly.vertices, atol=1e-12)


# ---------------------------------------------------------------- defects: the sweep against the quadratic reference


def reference_defects(vertices: np.ndarray, tol: float) -> list[str]:
    """The former O(n^2) polygon_defects: every vertex pair, every pair of non-adjacent edges."""
    from synth.model.simple import segments_intersect

    v = np.asarray(vertices, dtype=float)
    n = v.shape[0]
    out = [f"vertices {k} and {(k + 1) % n} coincide (zero-length edge {k})"
           for k in range(n) if np.linalg.norm(v[(k + 1) % n] - v[k]) <= tol]
    out += [f"vertices {i} and {j} are repeated" for i in range(n) for j in range(i + 2, n)
            if np.linalg.norm(v[i] - v[j]) <= tol and not (i == 0 and j == n - 1)]
    if out:
        return out
    for i in range(n):
        for j in range(i + 2, n):
            if not (i == 0 and j == n - 1) and segments_intersect(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n], tol):
                return [f"edges {i} and {j} intersect (the polygon is self-intersecting)"]
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if abs(area2) <= tol * max(float(np.max(np.ptp(v, axis=0))), tol):
        return ["the polygon has zero area (all vertices collinear)"]
    return ["the vertices are clockwise; list them counter-clockwise"] if area2 < 0 else []


def _kind(defects: list[str]) -> str:
    words = ("coincide", "repeated", "intersect", "zero area", "clockwise")
    return next((w for w in words if defects and w in defects[0]), "valid")


def _random_vertex_list(rng: np.random.Generator, mode: int) -> np.ndarray:
    n = int(rng.integers(3, 14))
    if mode == 0:  # a small integer grid: repeated vertices, vertices on edges, collinear overlaps
        return rng.integers(0, 5, size=(n, 2)).astype(float)
    if mode == 1:  # generic positions: mostly self-intersecting
        return rng.normal(size=(n, 2))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))  # star-shaped: simple unless rounded onto a grid
    v = rng.uniform(0.3, 1.0, n)[:, None] * np.column_stack((np.cos(ang), np.sin(ang)))
    return np.round(4 * v) / 4 if mode == 3 else v


@pytest.mark.slow
@pytest.mark.parametrize("mode", [0, 1, 2, 3])
def test_defects_agree_with_the_quadratic_reference_on_random_vertex_lists(mode: int) -> None:
    """On 1500 random vertex lists per kind, the sweep finds the same first defect as the O(n^2) reference; a
    reported pair of edges really intersects."""
    from synth.model.simple import segments_intersect

    rng = np.random.default_rng(100 + mode)
    kinds: set[str] = set()
    for _ in range(1500):
        v = _random_vertex_list(rng, mode)
        ref, got = reference_defects(v, 1e-9), polygon_defects(v, 1e-9)
        assert _kind(got) == _kind(ref), (v.tolist(), ref, got)
        kinds.add(_kind(ref))
        if _kind(ref) == "intersect":
            i, j = (int(w) for w in got[0].split()[1:4:2])
            n = len(v)
            assert abs(i - j) % n not in (1, n - 1)
            assert segments_intersect(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n], 1e-9), (v.tolist(), got)
        else:
            assert got == ref
    assert "intersect" in kinds and ("valid" in kinds or "clockwise" in kinds)


def _star(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    return rng.uniform(0.5, 1.0, n)[:, None] * np.column_stack((np.cos(ang), np.sin(ang)))


def _comb(teeth: int) -> np.ndarray:
    """A comb: long thin teeth close together (bad for grid bucketing, easy for a sweep), CCW."""
    pts = [(0.0, -0.1), (1.0, -0.1)]
    for k in reversed(range(teeth)):
        x0 = k / teeth
        x1 = x0 + 0.5 / teeth
        pts += [(x1, 0.0), (x1, 1.0), (x0, 1.0), (x0, 0.0)]
    return np.array(pts)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["star", "comb", "comb-rotated", "comb-transposed"])
def test_large_simple_polygons_are_valid(name: str) -> None:
    """Simple polygons of 4,000 to 10,000 vertices (random star, comb with 1,000 teeth, rotated, transposed and
    re-ordered CCW) have no defects; reflected (clockwise) they are reported clockwise."""
    v = {"star": _star(10_000), "comb": _comb(1000), "comb-rotated": _comb(1000) @ rot(0.7).T,
         "comb-transposed": _comb(1000)[::-1, ::-1]}[name]
    assert polygon_defects(v, 1e-9) == []
    assert polygon_defects(v[::-1], 1e-9) == ["the vertices are clockwise; list them counter-clockwise"]


def _with_spike(v: np.ndarray, k: int) -> np.ndarray:
    """The star ``v`` with vertex ``k`` moved to the far side (radius 3, opposite direction): its two edges run
    through the middle and out, crossing the boundary."""
    w = v.copy()
    w[k] = -3.0 * v[k] / np.linalg.norm(v[k])
    return w


@pytest.mark.parametrize(("name", "vertices", "words"), [
    ("vertex on a far edge", np.array([[0, 0], [4, 0], [4, 2], [2, 0], [0, 2]], dtype=float), "intersect"),
    ("vertical edges crossing", np.array([[0, 0], [2, 0], [2, 2], [1, 2], [1, -1], [0, -1]], dtype=float),
     "intersect"),
    ("collinear overlap", np.array([[0, 0], [3, 0], [3, 1], [2, 1], [2, 0], [1, 0], [1, 2], [0, 2]],
                                   dtype=float), "intersect"),
    ("spike back along itself", np.array([[0, 0], [3, 0], [1, 0], [1, 1], [0, 1]], dtype=float), "intersect"),
    ("pinched within the tolerance", np.array([[0, 0], [2, 0], [1, 1], [2, 2], [0, 2], [1, 1.0000000001]]),
     "repeated"),
    ("vertex a tolerance above an edge", np.array([[0, 0], [4, 0], [4, 2], [2, 5e-10], [0, 2]]), "intersect"),
    ("steep edge a tolerance from a vertex", np.array([[0, 0], [0, 4], [-2, 4], [5e-10, 2], [-2, 0]])[::-1],
     "intersect"),
    ("nested figure eight", np.array([[0, 0], [4, 0], [4, 4], [1, 4], [1, 1], [3, 1], [3, 3], [0, 3]],
                                     dtype=float), "intersect"),
])
def test_crafted_self_intersections_are_found(name: str, vertices: np.ndarray, words: str) -> None:
    """Vertices on far edges (exactly or within the tolerance, against flat and steep edges), crossing vertical
    edges, collinear overlaps, spikes and nested loops are self-intersections, as the reference also says."""
    got = polygon_defects(vertices, 1e-9)
    assert got and words in got[0], (name, got)
    assert _kind(reference_defects(vertices, 1e-9)) == _kind(got)


@pytest.mark.parametrize("k", [0, 17, 2500, 5000, 9999])
def test_one_spike_in_a_large_polygon_is_found(k: int) -> None:
    """A 10,000-vertex star with one vertex moved across (its edges cross the far boundary, everything else simple)
    is reported self-intersecting, naming one of the spike's edges and an edge it crosses."""
    from synth.model.simple import segments_intersect

    v = _with_spike(_star(10_000, seed=3), k)
    got = polygon_defects(v, 1e-9)
    assert len(got) == 1 and "intersect" in got[0]
    a, b = (int(w) for w in got[0].split()[1:4:2])
    n = len(v)
    assert {(k - 1) % n, k} & {a, b}
    assert segments_intersect(v[a], v[(a + 1) % n], v[b], v[(b + 1) % n], 1e-9)


@pytest.mark.slow
def test_diameter_is_the_largest_vertex_distance() -> None:
    """The hull-based diameter equals the all-pairs maximum, for small random polygons and for a 2,500-vertex
    convex one (rotating calipers), to the last bit."""
    rng = np.random.default_rng(7)
    ang = np.sort(rng.uniform(0, 2 * np.pi, 2500))
    cases = [rng.normal(size=(int(rng.integers(3, 60)), 2)) for _ in range(200)]
    cases += [rng.integers(0, 4, size=(12, 2)).astype(float) for _ in range(50)]
    cases += [np.column_stack((np.cos(ang), 0.3 * np.sin(ang)))]
    for v in cases:
        d = v[:, None, :] - v[None, :, :]
        assert Polygon(v).diameter == float(np.sqrt(np.max(np.sum(d * d, axis=-1))))


def reference_penetration(p: np.ndarray, q: np.ndarray, tol: float) -> str | None:
    """The former all-pairs penetration test (same order of checks, scalar loops)."""
    from synth.model.overlap import _collinear_overlap, point_depth
    from synth.model.simple import _on_segment, _orient, segments_cross

    n, m = len(p), len(q)
    for i in range(n):
        for j in range(m):
            if segments_cross(p[i], p[(i + 1) % n], q[j], q[(j + 1) % m], tol):
                return f"edge {i} of the first crosses edge {j} of the second"
    for first, other, (u, w) in (("first", "second", (p, q)), ("second", "first", (q, p))):
        for i in range(len(u)):
            if point_depth(w, u[i]) > tol:
                return f"vertex {i} of the {first} lies inside the {other}"
    for first, other, (u, w) in (("first", "second", (p, q)), ("second", "first", (q, p))):
        for i in range(len(u)):
            a, b = u[i], u[(i + 1) % len(u)]
            d = b - a
            ts = sorted([0.0, 1.0] + [min(1.0, max(0.0, float((x - a) @ d) / float(d @ d)))
                                      for x in w if _on_segment(a, b, x, tol)])
            for t0, t1 in zip(ts[:-1], ts[1:], strict=True):
                if (t1 - t0) * math.hypot(*d) > tol and point_depth(w, a + 0.5 * (t0 + t1) * d) > tol:
                    return f"edge {i} of the {first} passes through the interior of the {other}"
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        for j in range(m):
            c, d = q[j], q[(j + 1) % m]
            if (float((b - a) @ (d - c)) > 0 and abs(_orient(a, b, c)) <= tol and abs(_orient(a, b, d)) <= tol
                    and _collinear_overlap(a, b, c, d) > tol):
                return f"edge {i} of the first and edge {j} of the second overlap with the interiors on the same side"
    return None


@pytest.mark.slow
def test_penetration_agrees_with_the_all_pairs_reference() -> None:
    """On 800 random pairs of simple polygons (integer grids, with touching edges and vertices, and stars), the
    bounding-box-restricted penetration test gives the reference's message."""
    rng = np.random.default_rng(11)

    def simple() -> np.ndarray:
        while True:
            k = int(rng.integers(3, 9))
            if rng.random() < 0.4:
                v = rng.integers(0, 5, size=(k, 2)).astype(float)
            else:
                ang = np.sort(rng.uniform(0, 2 * np.pi, k))
                v = rng.uniform(0.5, 2, k)[:, None] * np.column_stack((np.cos(ang), np.sin(ang)))
                v = (np.round(2 * v) / 2 if rng.random() < 0.5 else v) + rng.integers(-2, 3, size=2)
            if not polygon_defects(v, 1e-9):
                return v

    overlaps = 0
    for _ in range(800):
        p, q = simple(), simple()
        want = reference_penetration(p, q, 1e-9)
        assert penetration(p, q, 1e-9) == want, (p.tolist(), q.tolist())
        overlaps += want is not None
    assert 100 < overlaps < 700
