"""Tests of polygons: mass properties against independent computations, defects, overlap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from synth import Polygon, contact_geometry
from synth.polygon import penetration, polygon_defects

from .strategies import SETTINGS, Scenario, convex_vertices, move, rot, scenarios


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
    from synth.polygon import deepest_inside, point_depth, points_depth, to_frame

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
