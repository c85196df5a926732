"""The C-edge section (eq. 4) of a box in a corner, against the ruling lines solved from the raw polygons, and the
tolerance that decides whether parallel ruling lines coincide (fast, deterministic companions of test_cedge.py)."""

from __future__ import annotations

import numpy as np
import pytest

from synth import IllPosedError, c_edge_section, c_edge_tangent, contact_geometry
from synth.geometry.cedge import c_edge_direction

from ..strategies import box_problem, outward, rot

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
WALL = [[-1.0, 0.0], [0.8, 0.0], [0.8, 2.0], [-1.0, 2.0]]  # edge 1 is x = 0.8, normal (1, 0)
CORNER = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
          {"type": "B", "mobile_vertex": 3, "fixed": 1, "fixed_edge": 1}]


def _in_corner():
    """The 1 x 0.5 box in the corner of the table and a wall: corner 0 on the table, corner 3 on the wall."""
    return box_problem([TABLE, WALL], CORNER, (1.3, 0.25, 0.0), (2.0, 0.8, 0.3))


def _ruling(problem, spec, phi):
    """``(N, d)`` of the type-B ruling line ``N . (x, y) = d``: the moved vertex on the fixed edge's line."""
    fix = problem.fixed[spec.fixed].vertices
    a, b = fix[spec.fixed_index], fix[(spec.fixed_index + 1) % len(fix)]
    N = outward(a, b)
    return N, float(N @ (a - rot(phi) @ problem.mobile.vertices[spec.mobile_index]))


@pytest.mark.parametrize("phi", [0.0, 0.05, -0.1, 0.4])
def test_section_of_a_corner_is_the_intersection_of_the_two_ruling_lines(phi):
    """At each orientation the section is the one point on both ruling lines (a 2 x 2 solve), with q = rho phi."""
    p = _in_corner()
    (Ni, di), (Nj, dj) = (_ruling(p, s, phi) for s in p.contacts)
    xy = np.linalg.solve(np.array([Ni, Nj]), np.array([di, dj]))
    sec = c_edge_section(p, p.contacts[0], p.contacts[1], phi)
    assert sec.kind == "point" and sec.direction is None
    np.testing.assert_allclose(sec.point, [xy[0], xy[1], p.rho * phi], atol=1e-14)
    if phi == 0.0:
        np.testing.assert_allclose(sec.point, p.p1, atol=1e-14)  # the start touches both


def test_section_is_symmetric_in_the_two_contacts():
    """Swapping the contacts gives the same point (the intersection does not depend on their order)."""
    p = _in_corner()
    a = c_edge_section(p, p.contacts[0], p.contacts[1], 0.2)
    b = c_edge_section(p, p.contacts[1], p.contacts[0], 0.2)
    np.testing.assert_allclose(a.point, b.point, atol=1e-14)


def _box_on_table_pair(second_y: float):
    """Corner 0 on the table's top (y = 0) and corner 1 on a second table top at y = ``second_y``."""
    low = [[-5.0, second_y - 1.0], [5.0, second_y - 1.0], [5.0, second_y], [-5.0, second_y]]
    return box_problem([TABLE, low], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
                                      {"type": "B", "mobile_vertex": 1, "fixed": 1, "fixed_edge": 2}],
                       (0.0, 0.25, 0.0), (1.0, 0.25, 0.0))


@pytest.mark.parametrize(("offset", "kind"), [(0.0, "line"), (0.5, "line"), (0.9, "line")])
def test_parallel_ruling_lines_coincide_within_the_tolerance(offset, kind):
    """Parallel faces whose ruling lines are ``offset`` tol apart are one line (a sliding C-edge) up to tol and
    distinct beyond it (a smaller ``tol``); ``tol`` defaults to the problem's."""
    base = _box_on_table_pair(0.0)
    tol = base.tol
    p = _box_on_table_pair(-offset * tol) if offset else base
    sec = c_edge_section(p, p.contacts[0], p.contacts[1], 0.0)
    assert sec.kind == kind
    assert c_edge_section(p, p.contacts[0], p.contacts[1], 0.0, tol=tol).kind == kind
    if offset:
        assert c_edge_section(p, p.contacts[0], p.contacts[1], 0.0, tol=0.1 * offset * tol).kind == "empty"
        assert c_edge_section(p, p.contacts[0], p.contacts[1], 0.0, tol=10 * offset * tol).kind == "line"
    if kind == "line":
        np.testing.assert_allclose(sec.direction, [1.0, 0.0, 0.0], atol=1e-15)
        np.testing.assert_allclose(sec.point[1:], [0.25, 0.0], atol=2 * tol)  # on the face: y = 0.25, q = 0


@pytest.mark.parametrize("sense", [1.0, -1.0])
def test_tangent_of_the_corner_points_toward_the_goal(sense):
    """The corner's C-edge tangent is unit(n'_i x n'_j) with t . toward > 0, and has unit length."""
    p = _in_corner()
    gi, gj = (contact_geometry(p, s) for s in p.contacts)
    toward = sense * (p.p2 - p.p1)
    t = c_edge_tangent(gi, gj, toward)
    c = np.cross(gi.n_prime, gj.n_prime)
    np.testing.assert_allclose(t, np.sign(c @ toward) * c / np.linalg.norm(c), atol=1e-15)
    assert float(t @ toward) > 0


def test_degenerate_thresholds_are_relative_to_the_normals_and_the_goal():
    """Normals 1e-10 rad apart (relative cross 1e-10) are degenerate at rel_tol 1e-9 and not at 1e-11; a goal
    direction with t . toward / |toward| = 1e-10 has no sense at 1e-9 and has one at 1e-11 (scale-free)."""
    a = (0.0, 1.0, 0.0)
    b = (1e-10, 1.0, 0.0)
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        c_edge_direction(a, b, (0.0, 0.0, 1.0))
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        c_edge_direction(tuple(1e6 * x for x in a), tuple(1e6 * x for x in b), (0.0, 0.0, 1.0))
    t = c_edge_direction(a, b, (0.0, 0.0, 1.0), rel_tol=1e-11)
    np.testing.assert_allclose(t, (0.0, 0.0, 1.0), atol=1e-15)
    a, b = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)  # t = (0, 0, 1)
    for scale in (1.0, 1e6):
        toward = (scale, 0.0, scale * 1e-10)
        with pytest.raises(IllPosedError, match="orthogonal"):
            c_edge_direction(a, b, toward)
        assert c_edge_direction(a, b, toward, rel_tol=1e-11) == (0.0, 0.0, 1.0)
        assert c_edge_direction(a, b, (0.0, 0.0, -scale), rel_tol=1e-11) == (-0.0, -0.0, -1.0)
