"""The orientation psi of the contact normal, against atan2 of hand-known normals."""

from __future__ import annotations

import math

import pytest

from synth.geometry.contact import contact_geometry

from ..strategies import box_problem

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
WALL = [[-1.0, -1.0], [0.8, -1.0], [0.8, 1.0], [-1.0, 1.0]]  # edge 1 is x = 0.8, normal (1, 0)


@pytest.mark.parametrize(("fixed", "edge", "start", "psi"), [(TABLE, 2, (0.0, 0.25, 0.0), math.pi / 2),
                                                             (WALL, 1, (1.3, 0.0, 0.0), 0.0)])
def test_normal_orientation_is_the_angle_of_the_normal(fixed, edge, start, psi):
    """The orientation psi is the angle of n in {W}: pi/2 for the table's top (n = (0, 1)), 0 for a wall facing +x."""
    pr = box_problem([fixed], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": edge}], start,
                     (start[0], start[1] + 0.5, 0.0))
    g = contact_geometry(pr, pr.contacts[0])
    assert g.psi == pytest.approx(psi, abs=1e-15)
    assert g.psi == pytest.approx(math.atan2(g.n[1], g.n[0]), abs=0)
