"""The polygon's building blocks that the contact detection and the simulator use: the convex hull, the rotating
calipers, the segment bounds of detection and the placement of the fixed polygons in the mobile frame, each against a
brute-force or rigid-motion computation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from synth import Polygon
from synth.errors import InputError
from synth.model.polygon import _calipers_max_d2, convex_hull, place, to_frame
from tests.strategies import outward, rot


def _all_pairs_d2(v: np.ndarray) -> float:
    d = v[:, None, :] - v[None, :, :]
    return float(np.max(np.sum(d * d, axis=-1)))


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e3])
def test_rotating_calipers_find_the_largest_squared_distance_of_a_convex_polygon(scale):
    """On 300 random convex polygons (3 to 40 vertices, counter-clockwise, at three scales) the calipers' squared
    diameter equals the all-pairs maximum."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        n = int(rng.integers(3, 41))
        ang = np.sort(rng.uniform(0, 2 * math.pi, n))
        if np.min(np.diff(np.concatenate((ang, [ang[0] + 2 * math.pi])))) < 1e-3:
            continue
        v = scale * (np.column_stack((rng.uniform(0.2, 2) * np.cos(ang), rng.uniform(0.2, 2) * np.sin(ang)))
                     @ rot(float(rng.uniform(-3, 3))).T + rng.normal(size=2))
        assert _calipers_max_d2(v.tolist()) == pytest.approx(_all_pairs_d2(v), rel=1e-12)


def test_the_convex_hull_is_scipys_hull_counter_clockwise():
    """On 300 random point clouds (3 to 30 points, integer grids with collinear and repeated points among them), the
    hull's vertices are qhull's (collinear points left out), in counter-clockwise order."""
    rng = np.random.default_rng(5)
    for trial in range(300):
        n = int(rng.integers(3, 31))
        pts = rng.integers(0, 5, size=(n, 2)).astype(float) if trial % 2 else rng.normal(size=(n, 2))
        if np.linalg.matrix_rank(pts - pts[0]) < 2:
            continue
        h = convex_hull(pts)
        ref = ConvexHull(pts)
        assert {tuple(p) for p in pts[h]} == {tuple(p) for p in pts[ref.vertices]}
        assert len(h) == len(ref.vertices)
        assert _signed_area(pts[h]) == pytest.approx(ref.volume, rel=1e-12)  # > 0: counter-clockwise


@pytest.mark.parametrize("pts", [[[2.0, 0.0], [0.0, 1.0], [1.0, 3.0]], [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
def test_the_hull_of_a_triangle_runs_counter_clockwise(pts):
    """Three points in general position give all three, counter-clockwise, whatever their order."""
    for order in ([0, 1, 2], [0, 2, 1], [2, 1, 0]):
        v = np.array(pts)[order]
        h = convex_hull(v)
        assert sorted(h.tolist()) == [0, 1, 2] and _signed_area(v[h]) > 0


def test_the_hull_of_one_or_two_points_is_those_points():
    """Fewer than three points are their own hull (sorted by coordinates)."""
    assert convex_hull(np.array([[1.0, 2.0]])).tolist() == [0]
    assert convex_hull(np.array([[3.0, 0.0], [1.0, 2.0]])).tolist() == [1, 0]


@pytest.mark.parametrize("tol", [0.0, 1e-3, 0.05])
def test_segment_bounds_accept_exactly_the_points_within_tol_of_an_edge(tol):
    """A point passes the bounds of edge e (|p @ M - c| <= bounds on both its rows) exactly when its distance from
    e's line is at most tol and its projection lies within tol of the segment (edge parameter in
    [-tol/L, 1 + tol/L]), checked on 4,000 points near the edges of a polygon with edges of different lengths."""
    poly = Polygon(np.array([[0.0, 0.0], [3.0, 0.0], [3.5, 0.4], [1.0, 2.0]]))
    M, c, inv_len = poly.segment_map
    b = poly.segment_bounds(tol)
    E = poly.n
    rng = np.random.default_rng(2)
    v = poly.vertices
    checked = 0
    for e in range(E):
        a, w = v[e], v[(e + 1) % E]
        d, L = w - a, float(np.linalg.norm(w - a))
        n = outward(a, w)
        for _ in range(1000):
            s = rng.uniform(-0.1, 1.1)
            g = rng.uniform(-2, 2) * max(tol, 1e-3)
            p = a + s * d + g * n
            r = np.abs(p @ M - c) <= b
            expect = abs(g) <= tol and -tol / L <= s <= 1 + tol / L
            margin = min(abs(abs(g) - tol), abs(s + tol / L) * L, abs(s - 1 - tol / L) * L)
            if margin > 1e-9:  # not within rounding of a bound
                assert bool(r[e] and r[E + e]) == expect, (e, s, g)
                checked += 1
    assert checked > 3500


def test_the_segment_bounds_of_each_tolerance_are_its_own():
    """Bounds asked for at one tolerance, then another, then the first again, are each tolerance's own:
    ``tol`` on the gaps and ``1/2 + tol/L`` on the edge parameters."""
    poly = Polygon(np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]))
    inv_len = poly.segment_map[2]
    for tol in (0.1, 0.2, 0.1):
        assert poly.segment_bounds(tol) == pytest.approx(np.concatenate((np.full(3, tol), 0.5 + tol * inv_len)))


def test_placing_three_fixed_polygons_gives_each_its_own_vertices_in_the_mobile_frame():
    """place() stacks every fixed polygon's vertices in the mobile frame and its per-polygon views are each polygon's
    own vertices there (R^T (p - t)), with the mobile polygon's vertices in the world (t + R v)."""
    mob = Polygon(np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]))
    fixed = (Polygon(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])),
             Polygon(np.array([[5.0, 5.0], [7.0, 5.0], [7.0, 6.0], [5.0, 6.0]])),
             Polygon(np.array([[-4.0, 0.0], [-3.0, -1.0], [-2.0, 0.0], [-2.5, 2.0], [-3.5, 2.0]])))
    x, y, phi = 0.3, -0.2, 0.7
    pl = place(mob, fixed, x, y, phi)
    R = rot(phi)
    assert pl.world == pytest.approx(mob.vertices @ R.T + np.array([x, y]))
    assert len(pl.fixed) == 3
    for f, view in zip(fixed, pl.fixed, strict=True):
        assert view == pytest.approx((f.vertices - np.array([x, y])) @ R)
    assert pl.fixed_stacked == pytest.approx(np.vstack([to_frame(f.vertices, x, y, phi) for f in fixed]))


def test_placing_among_no_fixed_polygons_gives_no_points():
    """With no fixed polygon the stacked list is empty and there are no views."""
    mob = Polygon(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    pl = place(mob, (), 1.0, 2.0, 0.5)
    assert pl.fixed_stacked == [] and pl.fixed == () and len(pl.world) == 3


def test_placement_is_the_array_transforms_to_round_off():
    """place() on plain floats gives the numbers of Polygon.transformed and to_frame to the last bits (numpy's
    matrix product may fuse a multiply and an add), at random poses of random polygons."""
    rng = np.random.default_rng(5)
    mob = Polygon(rng.normal(size=(6, 2)) * 3.0)
    fixed = (Polygon(rng.normal(size=(5, 2)) * 7.0), Polygon(rng.normal(size=(4, 2))))
    for x, y, phi in rng.normal(size=(50, 3)) * [2.0, 2.0, 3.0]:
        pl = place(mob, fixed, float(x), float(y), float(phi))
        close = {"rel": 4e-16, "abs": 4e-16 * 30.0}  # |coordinates| <= ~30 here
        assert np.array(pl.world) == pytest.approx(mob.transformed(x, y, phi), **close)
        assert np.array(pl.fixed_stacked) == pytest.approx(to_frame(np.vstack([f.vertices for f in fixed]), x, y,
                                                                    phi), **close)
        for part, f in zip(pl.fixed, fixed, strict=True):
            assert np.array(part) == pytest.approx(to_frame(f.vertices, x, y, phi), **close)


@pytest.mark.parametrize("bad", [math.nan, math.inf, "1"])
def test_placing_at_a_non_finite_pose_is_refused(bad):
    mob = Polygon(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]))
    with pytest.raises(InputError, match="phi"):
        place(mob, (), 0.0, 0.0, bad)


def test_a_polygons_vertices_and_edges_are_read_only_floats():
    """Vertices given as integers are stored as float64; the vertex and edge arrays cannot be written (a Polygon is a
    value: its cached geometry stays true)."""
    p = Polygon([[0, 0], [2, 0], [0, 1]])
    assert p.vertices.dtype == np.float64 and p._edges.dtype == np.float64
    assert p._edges == pytest.approx(np.array([[2.0, 0.0], [-2.0, 1.0], [0.0, -1.0]]))
    for a in (p.vertices, p._edges):
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a[0, 0] = 5.0


def test_bad_vertices_are_named_in_the_error():
    """A non-numeric vertex list is named with its type and value; a non-finite vertex by its index and value."""
    from synth.errors import InputError

    with pytest.raises(InputError, match=r"got str 'abc'$"):
        Polygon("abc")
    with pytest.raises(InputError, match=r"vertex 2 is \[nan, 1\.0\]$"):
        Polygon([[0.0, 0.0], [1.0, 0.0], [math.nan, 1.0], [0.0, math.inf]])
    with pytest.raises(InputError, match=r"vertex 0 is \[0\.0, -inf\]$"):
        Polygon([[0.0, -math.inf], [1.0, 0.0], [1.0, 1.0]])
