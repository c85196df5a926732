"""The plain-float desired motion (desired_velocity_scalars, called as the control-rate path calls it) against first
principles: one contact, the rotation about the contact point or the slide along the tangent that reaches the goal;
two contacts, the C-edge tangent toward the goal; the goal and tangent-plane tolerances on both sides."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import IllPosedError
from synth._types import Vec3
from synth.geometry.contact import ContactScalars, contact_geometry
from synth.geometry.desired import desired_velocity_scalars

from ..strategies import (
    SETTINGS,
    Scenario,
    box_problem,
    exact_gap,
    fd_gradient,
    fd_velocity,
    material_point,
    rot,
    scenarios,
)

FEW = {**SETTINGS, "max_examples": 25}
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
CORNER = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]


def _vec3(v: np.ndarray) -> Vec3:
    return float(v[0]), float(v[1]), float(v[2])


def _n_prime(sc: Scenario, k: int) -> np.ndarray:
    """``n'`` of contact ``k``: the gradient of its exact gap in ``(x, y, q)``, by finite differences."""
    spec = sc.specs[k]
    return fd_gradient(lambda p: exact_gap(sc.problem, spec, p), sc.p)


@settings(**FEW)
@given(sc=scenarios(n_contacts=1), alpha=st.floats(0.05, 0.6), sign=st.sampled_from([1.0, -1.0]),
       speed=st.floats(0.1, 3.0))
def test_one_contact_goal_by_rotation_about_the_contact_point_is_a_pure_rotation(sc: Scenario, alpha: float,
                                                                                 sign: float, speed: float) -> None:
    """A goal reached by rotating the mobile object rigidly by alpha about its contact point gets, by default, the
    motion that keeps the contact's material point still: tangent to the C-face, |v_t| = speed, q rising with
    alpha."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    p1 = sc.p
    a = sign * alpha
    xy2 = g.c + rot(a) @ (p1[:2] - g.c)
    p2 = np.array([xy2[0], xy2[1], p1[2] + sc.problem.rho * a])
    v = np.array(desired_velocity_scalars((g.scalars,), _vec3(p1), _vec3(p2), speed))
    assert float(np.linalg.norm(v)) == pytest.approx(speed, rel=1e-12)
    assert np.sign(v[2]) == sign
    assert abs(float(_n_prime(sc, 0) @ v)) <= 1e-7 * speed
    still = fd_velocity(material_point(sc.problem, g.c, p1), p1, v)
    assert float(np.linalg.norm(still)) <= 1e-7 * speed


@settings(**FEW)
@given(sc=scenarios(n_contacts=1), k=st.floats(0.05, 0.8), sign=st.sampled_from([1.0, -1.0]))
def test_one_contact_goal_by_sliding_is_a_pure_slide_toward_it(sc: Scenario, k: float, sign: float) -> None:
    """A goal reached by translating the mobile object along the contact tangent t gets the pure slide (t, 0)
    toward it: |v_t| = speed, no rotation, the material point at c sliding along t in the goal's sense."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    p1 = sc.p
    p2 = p1 + sign * k * np.array([g.t[0], g.t[1], 0.0])
    v = np.array(desired_velocity_scalars((g.scalars,), _vec3(p1), _vec3(p2), 2.0))
    np.testing.assert_allclose(v, 2.0 * sign * np.array([g.t[0], g.t[1], 0.0]), atol=1e-9)
    slide = fd_velocity(material_point(sc.problem, g.c, p1), p1, v)
    assert float(slide @ g.t) == pytest.approx(2.0 * sign, rel=1e-6)


@settings(**FEW)
@given(sc=scenarios(n_contacts=2), speed=st.floats(0.1, 3.0))
def test_two_contacts_move_along_the_c_edge_toward_the_goal(sc: Scenario, speed: float) -> None:
    """With two contacts v_t is parallel to n'_a x n'_b (tangent to both C-faces), |v_t| = speed, and its sense has
    v_t . (p2 - p1) > 0."""
    gs = tuple(contact_geometry(sc.problem, s).scalars for s in sc.specs)
    p1, p2 = sc.problem.p1, sc.problem.p2
    na, nb = _n_prime(sc, 0), _n_prime(sc, 1)
    t = np.cross(na, nb)
    d = p2 - p1
    if float(np.linalg.norm(t)) < 1e-3 * float(np.linalg.norm(na) * np.linalg.norm(nb)):
        return  # parallel C-face normals: no C-edge (tested elsewhere)
    if abs(float(t @ d)) < 1e-3 * float(np.linalg.norm(t) * np.linalg.norm(d)):
        return  # the goal is (nearly) orthogonal to the C-edge: no sense toward it (tested elsewhere)
    v = np.array(desired_velocity_scalars(gs, _vec3(p1), _vec3(p2), speed))
    assert float(np.linalg.norm(v)) == pytest.approx(speed, rel=1e-12)
    np.testing.assert_allclose(v, speed * np.sign(float(t @ d)) * t / float(np.linalg.norm(t)), atol=1e-6 * speed)
    assert float(v @ d) > 0


def _corner_on_table() -> tuple[Vec3, ContactScalars]:
    """The box's corner 0 on the table (n = (0, 1), c = (-0.5, 0), r = (0.5, 0.25), all exact in floating point)."""
    pr = box_problem([TABLE], CORNER, (0.0, 0.25, 0.0), (1.0, 0.25, 0.0))
    g = contact_geometry(pr, pr.contacts[0])
    assert (tuple(g.n), tuple(g.c), tuple(g.r)) == ((0.0, 1.0), (-0.5, 0.0), (0.5, 0.25))
    return (0.0, 0.25, 0.0), g.scalars


def test_default_goal_tolerance_is_tiny_on_both_sides() -> None:
    """Without keywords the goal tolerance is 1e-12: goals 0.5 and 1e-11 away along the table get the unit slide
    toward them, a goal 1e-13 away (and the start itself) is already reached."""
    p1, s = _corner_on_table()
    for dx in (0.5, -0.5, 1e-11, -1e-11):
        v = desired_velocity_scalars((s,), p1, (p1[0] + dx, p1[1], p1[2]), 1.0)
        np.testing.assert_allclose(v, (np.sign(dx), 0.0, 0.0), atol=1e-4)
    for dx in (1e-13, 0.0):
        with pytest.raises(IllPosedError, match="already at the goal"):
            desired_velocity_scalars((s,), p1, (p1[0] + dx, p1[1], p1[2]), 1.0)


def test_tangent_plane_tolerance_is_inclusive() -> None:
    """A goal 0.5 along the table and 0.25 off it (|p2 - p1| > 0.5) has the in-plane part alpha_s t_s of norm exactly
    0.5: with tol = 0.5 it gives no direction (inclusive, as the goal tolerance), with tol just below 0.5 the slide
    (1, 0, 0) toward it."""
    p1, s = _corner_on_table()
    p2 = (0.5, 0.5, 0.0)
    with pytest.raises(IllPosedError, match="off the C-face's tangent plane"):
        desired_velocity_scalars((s,), p1, p2, 1.0, tol=0.5)
    v = desired_velocity_scalars((s,), p1, p2, 1.0, tol=0.5 * (1 - 1e-12))
    assert v == pytest.approx((1.0, 0.0, 0.0), abs=1e-15)
