"""The desired motion of one contact (Prop. 5) computed by hand from the contact frame, in both the corrected and
the printed form of eq. 12, through the array API; and its goal tolerance."""

from __future__ import annotations

import numpy as np
import pytest

from synth import IllPosedError
from synth.geometry.contact import contact_geometry
from synth.geometry.desired import desired_velocity

from ..strategies import box_problem, rot

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
CORNER = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]


def _tilted_corner(goal):
    """The box on its corner 0 on a slope of 0.3 rad, tilted by 0.2 rad against it (n = (-sin 0.3, cos 0.3))."""
    slope = [[float(x) for x in rot(0.3) @ np.array(v)] for v in TABLE]
    xy = rot(0.3) @ -(rot(0.2) @ np.array([-0.5, -0.25]))
    return box_problem([slope], CORNER, (float(xy[0]), float(xy[1]), 0.5), goal)


def _by_hand(pr, literal: bool) -> np.ndarray:
    """Speed unit(alpha_r t_r + alpha_s t_s), p_aux = (p1 or c) + R(alpha_r) r, alpha_s = (p2 - p_aux) . t_s."""
    g = contact_geometry(pr, pr.contacts[0])
    p1, p2 = pr.p1, pr.p2
    alpha_r = (p2[2] - p1[2]) / pr.rho
    centre = p1[:2] if literal else g.c
    p_aux = centre + rot(alpha_r) @ g.r
    t_s = np.array([g.n[1], -g.n[0]])
    alpha_s = float((p2[:2] - p_aux) @ t_s)
    t_r = np.array([-g.r[1], g.r[0], pr.rho])
    w = alpha_r * t_r + alpha_s * np.array([t_s[0], t_s[1], 0.0])
    return pr.command.speed * w / np.linalg.norm(w)


@pytest.mark.parametrize("goal", [(1.0, 1.5, 0.9), (-0.7, 1.3, 0.1), (0.4, 2.0, 0.6)])
@pytest.mark.parametrize("literal", [False, True])
def test_one_contact_desired_motion_matches_the_contact_frame_by_hand(goal, literal):
    """For a tilted corner (n_x != 0) and goals that move x, y and the angle, v_t is speed unit(alpha_r t_r +
    alpha_s t_s), with p_aux rotated about the contact point (corrected) or about the reference point (printed)."""
    pr = _tilted_corner(goal)
    g = contact_geometry(pr, pr.contacts[0])
    assert abs(g.n[0]) > 0.1 and abs(pr.p1[1] - pr.p1[2]) > 0.1
    v = desired_velocity((g,), pr.p1, pr.p2, pr.command.speed, paper_literal=literal)
    np.testing.assert_allclose(v, _by_hand(pr, literal), atol=1e-14)


def test_goal_within_the_given_tolerance_is_already_reached():
    """A goal 1e-4 away is "already at the goal" at tol 1e-3 and gives a motion at tol 1e-12 (the default)."""
    pr = _tilted_corner((1.0, 1.5, 0.9))
    g = contact_geometry(pr, pr.contacts[0])
    p2 = pr.p1 + np.array([1e-4, 0.0, 0.0])
    with pytest.raises(IllPosedError, match="already at the goal"):
        desired_velocity((g,), pr.p1, p2, 1.0, tol=1e-3)
    assert np.linalg.norm(desired_velocity((g,), pr.p1, p2, 1.0)) == pytest.approx(1.0)
