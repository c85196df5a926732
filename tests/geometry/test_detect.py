"""Contact detection: placed contacts are found, false ones are rejected, and rigid motions change nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import Pose, detect_contacts
from synth.model.polygon import Polygon

from ..strategies import SETTINGS, rot, scenarios

TABLE = Polygon(np.array([[-3.0, -1.0], [3.0, -1.0], [3.0, 0.0], [-3.0, 0.0]]))


def _found(mobile: np.ndarray, fixed: tuple[Polygon, ...] = (TABLE,)) -> set[tuple[str, int, int, int]]:
    """Contact keys ``(type, mobile index, fixed polygon, fixed index)`` with the mobile polygon at the origin."""
    return {c.key() for c in detect_contacts(Polygon(mobile), fixed, Pose(0.0, 0.0, 0.0), 1e-9, 0.3)}


@settings(**SETTINGS)
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2))
def test_every_placed_contact_is_detected(sc):
    """Random convex polygons placed in contact (tests/strategies.py): detection finds each listed contact."""
    p = sc.problem
    found = {c.key() for c in detect_contacts(p.mobile, p.fixed, p.start, p.tol, p.mu, p.rho)}
    assert {c.key() for c in sc.specs} <= found


@pytest.mark.slow
@settings(**SETTINGS)
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2), st.floats(-math.pi, math.pi), st.floats(-3, 3),
       st.floats(-3, 3))
def test_detection_is_invariant_under_a_rigid_motion_of_the_world(sc, a, tx, ty):
    """Moving the fixed polygons and the mobile pose by the same rigid motion finds the same contacts."""
    p = sc.problem
    R = rot(a)
    fixed = tuple(Polygon(f.vertices @ R.T + np.array([tx, ty])) for f in p.fixed)
    c = R @ np.array([p.start.x, p.start.y]) + np.array([tx, ty])
    moved = Pose(float(c[0]), float(c[1]), p.start.phi + a)
    before = {k.key() for k in detect_contacts(p.mobile, p.fixed, p.start, p.tol, p.mu, p.rho)}
    after = {k.key() for k in detect_contacts(p.mobile, fixed, moved, p.tol, p.mu, p.rho)}
    assert before == after


def test_box_flat_on_table_has_its_two_bottom_vertices_in_contact():
    """A box resting on the table: B contacts at both bottom vertices (the bottom edge lies along the table)."""
    box = np.array([[-0.5, 0.0], [0.5, 0.0], [0.5, 0.5], [-0.5, 0.5]])
    assert _found(box) == {("B", 0, 0, 2), ("B", 1, 0, 2)}  # table edge 2 is its top


def test_vertex_on_the_line_with_an_edge_into_the_table_is_not_a_contact():
    """A triangle whose vertex lies on the table's surface line but whose edge dips below it is overlapping,
    not touching: that vertex is not reported (the adjacent-edge check)."""
    tri = np.array([[0.0, 0.0], [1.0, -0.3], [0.5, 1.0]])  # edge 0-1 goes below y = 0
    assert ("B", 0, 0, 2) not in _found(tri)
    ok = np.array([[0.0, 0.0], [1.0, 0.3], [0.5, 1.0]])  # the same vertex with both edges above
    assert _found(ok) == {("B", 0, 0, 2)}


def test_type_a_contact_needs_the_fixed_vertex_edges_outside_the_mobile_edge():
    """A fixed wedge's apex touching the mobile box's bottom edge is a type-A contact; if the wedge's edges
    rise into the box instead, it is not."""
    box = np.array([[-0.5, 0.0], [0.5, 0.0], [0.5, 0.5], [-0.5, 0.5]])
    wedge = Polygon(np.array([[-0.3, -1.0], [0.3, -1.0], [0.0, 0.0]]))  # apex at (0, 0), below the box
    assert _found(box, (wedge,)) == {("A", 0, 0, 2)}  # the box's bottom edge 0 on the apex, vertex 2
    inside = Polygon(np.array([[0.0, 0.0], [0.3, 0.4], [-0.3, 0.4]]))  # apex at (0, 0), opening into the box
    assert ("A", 0, 0, 0) not in _found(box, (inside,))


@pytest.mark.slow
@settings(**SETTINGS)
@given(scenarios(n_contacts=2), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.1, 0.1))
def test_a_shared_placement_gives_the_same_contacts_and_depth(sc, dx, dy, dphi):
    """Detection and the penetration test given one precomputed placement (two fixed polygons, stacked and
    sliced) agree with computing it themselves; the depth equals the scalar point_depth of every vertex of
    each polygon in the other, placed in {W} by the tests' own rigid motion, at the start and at a nearby,
    possibly overlapping, pose."""
    from synth.analysis.simulation import penetration_depth
    from synth.model.overlap import point_depth
    from synth.model.polygon import place

    from ..strategies import move

    p = sc.problem
    for pose in (p.start, Pose(p.start.x + dx, p.start.y + dy, p.start.phi + dphi)):
        pl = place(p.mobile, p.fixed, pose.x, pose.y, pose.phi)
        assert detect_contacts(p.mobile, p.fixed, pose, p.tol, p.mu, placement=pl) == \
            detect_contacts(p.mobile, p.fixed, pose, p.tol, p.mu)
        world = np.array([move(v, pose.x, pose.y, pose.phi) for v in p.mobile.vertices])
        depths = [point_depth(f.vertices, w) for f in p.fixed for w in world]
        depths += [point_depth(world, v) for f in p.fixed for v in f.vertices]
        expected = max(0.0, max(depths))
        assert penetration_depth(p, pose, pl) == pytest.approx(expected, abs=1e-12)
        assert penetration_depth(p, pose) == pytest.approx(expected, abs=1e-12)

