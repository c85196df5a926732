"""The thresholds of the desired motion and its modes: the stick tolerance of desired_modes on both sides, the
goal tolerance at equality, the goal off the tangent plane, and the hot path's defaults (the corrected eq. 12)."""

from __future__ import annotations

import numpy as np
import pytest

from synth import IllPosedError
from synth.geometry.contact import contact_geometry
from synth.geometry.desired import STICK_REL_TOL, desired_modes, desired_velocity, desired_velocity_floats

from ..strategies import box_problem, rot

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
CORNER = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]


def _on_slope():
    """The box on its corner 0 on a slope of 0.3 rad, tilted 0.2 rad against it: n_x, n_y and v_q / rho all
    differ from 0 and from +-1."""
    slope = [[float(x) for x in rot(0.3) @ np.array(v)] for v in TABLE]
    xy = rot(0.3) @ -(rot(0.2) @ np.array([-0.5, -0.25]))
    return box_problem([slope], CORNER, (float(xy[0]), float(xy[1]), 0.5), (1.0, 1.5, 0.9))


@pytest.mark.parametrize(("k", "mode"), [(0.99, "stick"), (-0.99, "stick"), (1.01, "slide+"), (-1.01, "slide-")])
def test_desired_mode_is_stick_up_to_the_relative_tolerance_of_both_speeds(k, mode):
    """A desired motion of size ~17 whose sliding speed v_f . v_t is k times STICK_REL_TOL |v_t| |v_f| (numpy norms)
    sticks for |k| < 1 and slides in the sense of k beyond (1 % either side of the threshold)."""
    pr = _on_slope()
    g = contact_geometry(pr, pr.contacts[0])
    vf = g.v_f
    assert all(abs(abs(x) - 1.0) > 0.04 for x in (g.n[0], g.n[1], vf[2]))  # x * x differs from x / x
    w = np.array([10.0, 10.0, -10.0])
    u = w - (w @ vf) / (vf @ vf) * vf  # no sliding
    assert min(abs(u)) > 9.0
    threshold = STICK_REL_TOL * np.linalg.norm(u) * np.linalg.norm(vf)
    v_t = u + k * threshold * vf / (vf @ vf)
    assert float(v_t @ vf) == pytest.approx(k * threshold, rel=1e-3)
    assert desired_modes((g,), v_t) == (mode,)
    assert desired_modes((g,), tuple(float(x) for x in v_t)) == (mode,)


def test_goal_exactly_at_the_tolerance_is_reached():
    """The goal tolerance is inclusive: a goal exactly tol = 0.5 away (|d| = 0.5 in floating point) is the start."""
    pr = _on_slope()
    g = contact_geometry(pr, pr.contacts[0])
    p1 = (0.25, 0.5, 0.125)
    with pytest.raises(IllPosedError, match="already at the goal"):
        desired_velocity_floats((g,), p1, (0.75, 0.5, 0.125), 1.0, tol=0.5)
    assert desired_velocity_floats((g,), p1, (0.75, 0.5, 0.125), 1.0, tol=0.25)


def test_goal_straight_off_the_face_gives_no_direction():
    """A goal straight above a corner on the table (along the normal, no rotation) is reached neither by rotating
    about the contact point nor by sliding: IllPosedError saying so."""
    pr = box_problem([TABLE], CORNER, (0.0, 0.25, 0.0), (0.0, 1.25, 0.0))
    g = contact_geometry(pr, pr.contacts[0])
    with pytest.raises(IllPosedError, match="off the C-face's tangent plane"):
        desired_velocity((g,), pr.p1, pr.p2, 1.0)


def test_three_contacts_have_no_desired_motion():
    """The desired motion is defined for one or two contacts: three are refused, naming the count."""
    pr = _on_slope()
    g = contact_geometry(pr, pr.contacts[0])
    with pytest.raises(IllPosedError, match="one or two contacts, not 3"):
        desired_velocity((g, g, g), pr.p1, pr.p2, 1.0)


def test_hot_path_defaults_to_the_corrected_eq_12_and_a_tiny_goal_tolerance():
    """Without keywords the plain-float path rotates p_aux about the contact point (corrected eq. 12, as the array
    API's default) and accepts a goal 1e-3 away (the default tolerance is 1e-12)."""
    pr = _on_slope()
    g = contact_geometry(pr, pr.contacts[0])
    p1, p2 = tuple(float(x) for x in pr.p1), tuple(float(x) for x in pr.p2)
    fixed = desired_velocity((g,), pr.p1, pr.p2, 1.0, paper_literal=False)
    literal = desired_velocity((g,), pr.p1, pr.p2, 1.0, paper_literal=True)
    assert np.linalg.norm(fixed - literal) > 1e-3
    np.testing.assert_allclose(desired_velocity_floats((g,), p1, p2, 1.0), fixed, atol=1e-15)
    near = (p1[0] + 1e-3, p1[1], p1[2])
    assert np.linalg.norm(desired_velocity_floats((g,), p1, near, 1.0)) == pytest.approx(1.0)
