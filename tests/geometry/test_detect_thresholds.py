"""Contact detection at its thresholds: the vertex-edge candidates at and beyond each bound, the adjacent edges'
entry test on both sides of ``tol max(1, |d|)``, and the refused tolerances and frictions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import Pose, detect_contacts
from synth.model.polygon import Polygon

from ..strategies import SETTINGS

TABLE = Polygon(np.array([[-3.0, -1.0], [3.0, -1.0], [3.0, 0.0], [-3.0, 0.0]]))


@settings(**SETTINGS)
@given(st.integers(0, 2**32 - 1), st.sampled_from([1e-9, 1e-6, 1e-3]), st.sampled_from([1e-6, 1.0, 1e6]))
def test_candidates_are_the_points_within_tol_of_an_edge_segment(seed, tol, scale):
    """``_candidates`` against the segment test from first principles (the point's offset from the edge's line
    and its position along the edge), on points placed just inside and just outside each bound: at 0.5 and 1.5
    ``tol`` off the line, and at 0.5 and 1.5 ``tol`` beyond either end, and far away."""
    from synth.geometry.detect import _candidates

    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, 5))
    poly = Polygon(scale * np.column_stack((np.cos(ang), np.sin(ang))) * rng.uniform(0.5, 2.0))
    t = tol * scale
    pts = []
    for a, b in zip(poly.vertices, np.roll(poly.vertices, -1, axis=0), strict=True):
        d = b - a
        L = float(np.hypot(*d))
        u, n = d / L, np.array([d[1], -d[0]]) / L
        for s, off in ((rng.uniform(0.1, 0.9) * L, 0.5 * t), (rng.uniform(0.1, 0.9) * L, -1.5 * t),
                       (-0.5 * t, 0.0), (L + 1.5 * t, 0.0), (L + 0.5 * t, 0.3 * t), (0.5 * L, 3.0 * scale)):
            pts.append(a + s * u + off * n)
    pts_l = np.array(pts).tolist()

    def near(p, k):
        a, b = poly.vertices[k], poly.vertices[(k + 1) % poly.n]
        d = b - a
        L = float(np.hypot(*d))
        gap = float(np.dot(p - a, np.array([d[1], -d[0]]) / L))
        s = float(np.dot(p - a, d / L))
        return abs(gap) <= t and -t <= s <= L + t

    expected = [(i, k) for i, p in enumerate(np.array(pts)) for k in range(poly.n) if near(p, k)]
    # the construction puts points on both sides of each bound (decided far from round-off)
    assert _candidates(pts_l, poly, t) == expected
    assert 0 < len(expected) < len(pts)


TOL = 2.0**-20  # dyadic: the thresholds below are hit exactly, with no rounding


def test_candidates_include_points_exactly_at_each_bound():
    """A point exactly ``tol`` off the edge's line on either side, and exactly ``tol`` beyond either end of the
    edge, is a candidate of that edge (the bounds are inclusive): the square [0, 4]^2, its bottom edge 0 from (0, 0)
    to (4, 0), with ``tol = 2^-20`` so that every gap and segment position below is exact."""
    from synth.geometry.detect import _candidates

    square = Polygon(np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]))
    pts = [[2.0, -TOL], [2.0, TOL], [-TOL, 0.0], [4.0 + TOL, 0.0], [2.0, -2.0 * TOL], [4.0 + 2.0 * TOL, 0.0]]
    got = _candidates(pts, square, TOL)
    assert [(i, e) for i, e in got if e == 0] == [(0, 0), (1, 0), (2, 0), (3, 0)]  # not 4 and 5: 2 tol away


@pytest.mark.parametrize(("n", "d", "ok"), [
    # n'.d against -tol max(1, |d|): a long adjacent edge (|d| ~ 4) may dip by up to 4 tol, a short one by tol
    ((0.0, 1.0), (4.0, -2.0 * TOL), True),
    ((0.0, 1.0), (4.0, -5.0 * TOL), False),
    ((0.0, 1.0), (0.5, -0.5 * TOL), True),
    ((0.0, 1.0), (0.5, -1.5 * TOL), False),
    ((0.0, 1.0), (0.5, -TOL), True),  # exactly at the bound: not entering
    # |d| = 5 from both components: the dip n'.d = -4.5 tol is within 5 tol
    ((0.6, 0.8), (4.0, -3.0 - 5.625 * TOL), True),
    ((0.6, 0.8), (4.0, -3.0 - 6.875 * TOL), False),
])
def test_an_adjacent_edge_enters_the_other_polygon_beyond_tol_times_its_length(n, d, ok):
    """``_adjacent_ok`` on both sides of its threshold ``n . d < -tol max(1, |d|)`` for the edge ``d`` from the
    contact vertex to its next neighbour (the previous one lies along ``n``'s tangent, never entering)."""
    from synth.geometry.detect import _adjacent_ok

    pts = [[0.0, 0.0], [d[0], d[1]], [0.0, 2.0], [-n[1], n[0]]]  # vertex 0; neighbours 1 (tested) and 3 (tangent)
    assert _adjacent_ok(n, pts, 0, TOL) is ok


def test_both_neighbours_of_the_contact_vertex_and_no_other_decide_adjacency():
    """Vertex 2 of a quadrilateral on a table: its neighbours are vertices 1 and 3. Vertex 1 below the table
    makes the pair no contact; vertex 0 below the table (not a neighbour) does not."""
    from synth.geometry.detect import _adjacent_ok

    up = (0.0, 1.0)
    assert _adjacent_ok(up, [[-1.0, -1.0], [-1.0, 1.0], [0.0, 0.0], [1.0, 1.0]], 2, TOL)
    assert not _adjacent_ok(up, [[-1.0, 1.0], [-1.0, -1.0], [0.0, 0.0], [1.0, 1.0]], 2, TOL)
    assert not _adjacent_ok(up, [[-1.0, 1.0], [-1.0, 2.0], [0.0, 0.0], [1.0, -1.0]], 2, TOL)


@pytest.mark.parametrize(("tol", "mu", "field"), [(math.inf, 0.3, "tol"), (-1e-9, 0.3, "tol"), ("1e-9", 0.3, "tol"),
                                                  (1e-9, math.inf, "mu"), (1e-9, -0.1, "mu"), (1e-9, None, "mu")])
def test_detection_refuses_a_tolerance_or_friction_that_is_not_a_finite_non_negative_number(tol, mu, field):
    from synth.errors import InputError

    with pytest.raises(InputError, match=field):
        detect_contacts(TABLE, (TABLE,), Pose(0.0, 5.0, 0.0), tol, mu)


def test_detection_runs_at_a_finite_pose_whose_coordinates_overflow_when_summed():
    """A pose of finite numbers is valid even where ``x + y + phi`` overflows (the quick gate then fails and the
    full checks accept it): detection runs, and finds no contact that far away."""
    assert detect_contacts(TABLE, (TABLE,), Pose(1e308, 1e308, 0.0), 1e-9, 0.3) == []


@pytest.mark.parametrize(("args", "message"), [
    ((None, (TABLE,)), r"mobile must be a Polygon"),
    ((TABLE, TABLE), r"fixed must be a tuple of Polygon, got Polygon"),
    ((TABLE, [TABLE]), r"fixed must be a tuple of Polygon, got list \[Polygon"),
])
def test_detection_names_the_polygon_argument_that_is_wrong(args, message):
    from synth.errors import InputError

    with pytest.raises(InputError, match=message):
        detect_contacts(*args, Pose(0.0, 5.0, 0.0), 1e-9, 0.3)
