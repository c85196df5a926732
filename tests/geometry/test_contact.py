"""First-principles tests of one basic contact: gap gradient, contact frames, friction cone."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import ContactSpec, Problem, contact_geometry, make_problem

from ..strategies import (
    SETTINGS,
    Scenario,
    cross2,
    exact_gap,
    fd_gradient,
    fd_velocity,
    material_point,
    rot,
    scenarios,
    unit,
)

VELOCITY = st.tuples(*[st.floats(-1, 1)] * 3).map(np.array).filter(lambda v: float(np.linalg.norm(v)) > 0.1)


def one_contact(kind: str | None = None, mu: float | None = None) -> st.SearchStrategy[Scenario]:
    """Random single-contact scenario (type drawn unless given)."""
    return scenarios(kinds=None if kind is None else [kind], mu=mu)


def physical_generalized_force(f: np.ndarray, c: np.ndarray, p: np.ndarray, rho: float) -> np.ndarray:
    """``(f_x, f_y, tau / rho)`` of a force ``f`` applied at ``c``, ``tau = (c - (x, y)) x f``."""
    return np.array([f[0], f[1], cross2(c - p[:2], f) / rho])


@settings(**SETTINGS)
@given(one_contact())
def test_gap_at_start_is_zero(sc: Scenario) -> None:
    """The constructed contact holds: the library's gap and the exact signed distance are zero."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    assert abs(g.gap) < 1e-12
    assert abs(exact_gap(sc.problem, spec, sc.p)) < 1e-12
    assert 0 < g.edge_param < 1


@settings(**SETTINGS)
@given(one_contact(), st.tuples(*[st.floats(-0.3, 0.3)] * 3).map(np.array))
def test_gap_matches_exact_signed_distance_off_the_face(sc: Scenario, dp: np.ndarray) -> None:
    """Off the C-face, ContactGeometry.gap is the exact signed distance of the contact vertex from the edge line."""
    (spec,) = sc.specs
    p = sc.p + dp
    pose = sc.problem.start.from_generalized(p, sc.problem.rho)
    assert contact_geometry(sc.problem, spec, pose).gap == pytest.approx(exact_gap(sc.problem, spec, p), abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["A", "B"])
@settings(**SETTINGS)
@given(st.data(), st.tuples(*[st.floats(-0.3, 0.3)] * 3).map(np.array))
def test_n_prime_is_finite_difference_gradient_of_exact_gap(kind: str, data: st.DataObject, dp: np.ndarray) -> None:
    """The n' equals the central finite-difference gradient of the exact gap in (x, y, q), on and off the C-face."""
    sc = data.draw(one_contact(kind))
    (spec,) = sc.specs
    for p in (sc.p, sc.p + dp):
        pose = sc.problem.start.from_generalized(p, sc.problem.rho)
        g = contact_geometry(sc.problem, spec, pose)
        fd = fd_gradient(lambda z: exact_gap(sc.problem, spec, z), p)
        np.testing.assert_allclose(g.n_prime, fd, atol=1e-7)


@settings(**SETTINGS)
@given(one_contact(), st.floats(-math.pi, math.pi))
def test_rotation_about_contact_point_keeps_contact_exactly(sc: Scenario, alpha: float) -> None:
    """Exact rotation about c by any angle (p_xy = c + R(alpha) r, corrected eq. 12) keeps the gap zero (A and B)."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    rho = sc.problem.rho
    xy = g.c + rot(alpha) @ g.r
    p = np.array([xy[0], xy[1], sc.p[2] + rho * alpha])
    assert abs(exact_gap(sc.problem, spec, p)) < 1e-12
    if spec.type == "B":  # the contact vertex itself stays at c
        x, y, phi = p[0], p[1], p[2] / rho
        w = np.array([x, y]) + rot(phi) @ sc.problem.mobile.vertices[spec.mobile_index]
        np.testing.assert_allclose(w, g.c, atol=1e-12)


@settings(**SETTINGS)
@given(one_contact(), st.floats(-math.pi, math.pi))
def test_printed_eq12_is_off_the_face_by_n_dot_r(sc: Scenario, alpha: float) -> None:
    """Erratum: printed eq. 12 (p1_xy + R(alpha) r) is the corrected point shifted by r; its gap is n(phi1+alpha).r."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    rho = sc.problem.rho
    xy = sc.p[:2] + rot(alpha) @ g.r
    gap = exact_gap(sc.problem, spec, np.array([xy[0], xy[1], sc.p[2] + rho * alpha]))
    n_then = g.n if spec.type == "B" else rot(alpha) @ g.n  # a type-A normal turns with the object
    assert gap == pytest.approx(float(n_then @ g.r), abs=1e-12)
    if alpha == 0.0:
        assert gap == pytest.approx(g.v_q, abs=1e-12)


@settings(**SETTINGS)
@given(one_contact())
def test_motion_along_t_r_changes_gap_to_second_order(sc: Scenario) -> None:
    """A straight step along t_r changes the exact gap only at second order; along n_hat at first order."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    tr = unit(g.t_r)
    gap = [exact_gap(sc.problem, spec, sc.p + s * tr) for s in (1e-2, 1e-3)]
    assert abs(gap[1]) <= 0.012 * abs(gap[0]) + 1e-13
    assert exact_gap(sc.problem, spec, sc.p + 1e-3 * g.n_hat) == pytest.approx(1e-3 * np.linalg.norm(g.n_prime),
                                                                                rel=1e-2)


@settings(**SETTINGS)
@given(one_contact(), VELOCITY)
def test_v_f_and_n_prime_give_material_point_sliding_and_normal_speed(sc: Scenario, v: np.ndarray) -> None:
    """v_f . v is the speed along t = (n_y, -n_x) of the mobile material point at c, and n' . v its normal speed."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    vel = fd_velocity(material_point(sc.problem, g.c, sc.p), sc.p, v)
    t = np.array([g.n[1], -g.n[0]])
    assert float(g.v_f @ v) == pytest.approx(float(t @ vel), abs=1e-8)
    assert float(g.n_prime @ v) == pytest.approx(float(g.n @ vel), abs=1e-8)
    # the normal speed is also the rate of the exact gap
    rate = (exact_gap(sc.problem, spec, sc.p + 1e-6 * v) - exact_gap(sc.problem, spec, sc.p - 1e-6 * v)) / 2e-6
    assert float(g.n_prime @ v) == pytest.approx(rate, abs=1e-8)


@settings(**SETTINGS)
@given(one_contact())
def test_t_r_is_pure_rotation_about_contact_point_and_t_s_pure_sliding(sc: Scenario) -> None:
    """Along t_r the material point at c is at rest and phi increases; along t_s it slides along t without rotation."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    at = material_point(sc.problem, g.c, sc.p)
    np.testing.assert_allclose(fd_velocity(at, sc.p, g.t_r), 0.0, atol=1e-8)
    assert g.t_r[2] > 0
    np.testing.assert_allclose(fd_velocity(at, sc.p, g.t_s), g.t, atol=1e-8)
    assert g.t_s[2] == 0


@settings(**SETTINGS)
@given(one_contact())
def test_contact_frames_are_orthonormal_right_handed(sc: Scenario) -> None:
    """[t_r_hat, t_p, n_hat], [t_q, t_s, n_hat] orthonormal, det +1; t_q has q > 0; t_r, t_s orthogonal to n'."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    fd = fd_gradient(lambda z: exact_gap(sc.problem, spec, z), sc.p)
    for frame in (np.column_stack((unit(g.t_r), g.t_p, g.n_hat)), np.column_stack((g.t_q, g.t_s, g.n_hat))):
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0, abs=1e-12)
    assert g.t_q[2] > 0
    assert abs(float(g.t_r @ fd)) < 1e-6 * np.linalg.norm(g.t_r)
    assert abs(float(g.t_s @ fd)) < 1e-6
    np.testing.assert_allclose(g.n_hat, unit(fd), atol=1e-7)


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact(), VELOCITY)
def test_cone_edges_are_images_of_coulomb_edges_by_virtual_work(sc: Scenario, v: np.ndarray) -> None:
    """e_plus/e_minus are parallel to the generalized force of f = n +- mu t at c (virtual work: G.v = f.velocity)."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    t = np.array([g.n[1], -g.n[0]])
    vel = fd_velocity(material_point(sc.problem, g.c, sc.p), sc.p, v)
    for sense, e in ((+1, g.e_plus), (-1, g.e_minus)):
        f = g.n + sense * g.mu * t
        G = physical_generalized_force(f, g.c, sc.p, sc.problem.rho)
        assert float(G @ v) == pytest.approx(float(f @ vel), abs=1e-8)  # virtual work
        np.testing.assert_allclose(e, unit(G), atol=1e-12)
        assert float(G @ e) > 0


@settings(**SETTINGS)
@given(one_contact(mu=0.5))
def test_printed_cone_from_n_hat_differs_when_n_q_nonzero(sc: Scenario) -> None:
    """Erratum: unit(n_hat +- mu v_f) is the Coulomb edge of mu * |n'|, not of mu, so it differs whenever n_q != 0."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    t = np.array([g.n[1], -g.n[0]])
    rho = sc.problem.rho
    nq = cross2(g.n, g.r)
    printed = unit(g.n_hat + g.mu * g.v_f)
    np.testing.assert_allclose(g.cone_edge(+1, normalized_normal=True), printed, atol=1e-12)
    mu_eff = g.mu * math.sqrt(1 + (nq / rho) ** 2)
    np.testing.assert_allclose(printed, unit(physical_generalized_force(g.n + mu_eff * t, g.c, sc.p, rho)),
                               atol=1e-12)
    true = unit(physical_generalized_force(g.n + g.mu * t, g.c, sc.p, rho))
    if abs(nq) > 1e-2 * rho:
        assert float(np.linalg.norm(printed - true)) > 1e-7
    else:
        assert float(np.linalg.norm(printed - true)) < 1e-3


def test_printed_cone_equals_true_cone_when_n_q_is_zero() -> None:
    """With the reference point straight above the contact (n_q = 0), n_hat = n' and both cones coincide."""
    p = make_problem({
        "mu": 0.4, "mobile": {"vertices": [[0.0, -0.5], [1.0, 0.2], [-1.0, 0.2]]},
        "fixed": [{"vertices": [[-3.0, -1.0], [3.0, -1.0], [3.0, 0.0], [-3.0, 0.0]]}],
        "start": {"x": 0.3, "y": 0.5, "phi": 0.0}, "goal": {"x": 1.0, "y": 0.5, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})
    g = contact_geometry(p, p.contacts[0])
    assert g.n_q == pytest.approx(0.0, abs=1e-15)
    for s in (+1, -1):
        np.testing.assert_allclose(g.cone_edge(s, normalized_normal=True), g.cone_edge(s), atol=1e-15)


@settings(**SETTINGS)
@given(one_contact())
def test_ne_plus_minus_are_n_prime_dot_physical_cone_edges(sc: Scenario) -> None:
    """ne_plus / ne_minus equal (FD gradient of the exact gap) . unit(generalized force of n +- mu t)."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    grad = fd_gradient(lambda z: exact_gap(sc.problem, spec, z), sc.p)
    t = np.array([g.n[1], -g.n[0]])
    for sense, ne in ((+1, g.ne_plus), (-1, g.ne_minus)):
        G = physical_generalized_force(g.n + sense * g.mu * t, g.c, sc.p, sc.problem.rho)
        assert ne == pytest.approx(float(grad @ unit(G)), abs=1e-7)


def _tall_rod(mu: float = 1.0) -> Problem:
    """A rod standing on a table on one corner, reference point far above and to the side, small rho."""
    return make_problem({
        "mu": mu, "rho": 0.1,
        "mobile": {"vertices": [[-1.0, -3.0], [0.6, -2.8], [0.6, 1.0], [-1.2, 1.0]]},
        "fixed": [{"vertices": [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]}],
        "start": {"x": 0.0, "y": 3.0, "phi": 0.0}, "goal": {"x": 1.0, "y": 3.0, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})


def test_cone_edge_pointing_into_the_obstacle_is_flagged() -> None:
    """With large |r|, small rho and mu = 1 (n_q v_q large), n'.e_plus <= 0: flagged by ne_plus, not by ne_minus."""
    p = _tall_rod()
    g = contact_geometry(p, p.contacts[0])
    # r = (1, 3), n = (0, 1): n_q = -1, v_q = 3; n' = (0, 1, -10), v_f = (1, 0, 30), n' + v_f = (1, 1, 20)
    np.testing.assert_allclose(g.r, [1.0, 3.0], atol=1e-12)
    assert g.ne_plus == pytest.approx((101 - 300) / math.sqrt(402), rel=1e-12)
    rho = 0.1
    G = physical_generalized_force(g.n + 1.0 * g.t, g.c, p.p1, rho)
    grad = fd_gradient(lambda z: exact_gap(p, p.contacts[0], z), p.p1)
    assert g.ne_plus == pytest.approx(float(grad @ unit(G)), abs=1e-7)
    assert g.ne_plus <= 0
    assert g.ne_minus > 0


@settings(**SETTINGS)
@given(one_contact(), VELOCITY)
def test_prop8_selection_by_t_p_agrees_with_sliding_sense(sc: Scenario, v: np.ndarray) -> None:
    """For tangent motions, sign(v . t_p) = sign(v_f . v): Prop. 8's rule picks e_minus exactly when v_f . v > 0."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    vt = v - float(v @ g.n_hat) * g.n_hat
    a, b = float(vt @ g.t_p), float(g.v_f @ vt)
    assert float(g.v_f @ g.t_p) > 0
    assert a * b >= -1e-12
    assert abs(b) == pytest.approx(abs(a) * float(g.v_f @ g.t_p), abs=1e-12)


def test_contact_geometry_type_a_closed_form() -> None:
    """Type A anchor: a box edge resting on a fixed corner has n = -(box edge outward normal) and c = the corner."""
    p = make_problem({
        "mu": 0.3, "mobile": {"vertices": [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]},
        "fixed": [{"vertices": [[-0.2, -1.0], [0.2, -0.25], [-0.6, -0.25]]}],
        "start": {"x": 0.0, "y": 0.0, "phi": 0.0}, "goal": {"x": 1.0, "y": 0.0, "phi": 0.0},
        "contacts": [{"type": "A", "mobile_edge": 0, "fixed": 0, "fixed_vertex": 1}]})
    g = contact_geometry(p, p.contacts[0])
    np.testing.assert_allclose(g.n, [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(g.c, [0.2, -0.25], atol=1e-15)
    np.testing.assert_allclose(g.r, [-0.2, 0.25], atol=1e-15)
    assert g.n_q == pytest.approx(0.2)
    assert g.v_q == pytest.approx(0.25)
    assert g.edge_param == pytest.approx(0.7)


def test_contact_spec_is_what_the_problem_lists() -> None:
    """ContactSpec from make_problem carries the listed features and the per-contact mu."""
    p = _tall_rod(mu=0.7)
    assert p.contacts == (ContactSpec("B", 0, 0, 2, 0.7),)


@settings(**SETTINGS)
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3),
       st.floats(-0.5, 0.5))
def test_gap_and_normal_is_the_exact_gap_and_its_gradient(sc, dx, dy, dphi):
    """The projection's plain-float gap equals the exact gap (tests/strategies.exact_gap) away from the
    contact, and its normal equals ContactGeometry's n' (itself checked against finite differences)."""
    from synth.geometry.contact import gap_and_normal
    from synth.model.problem import Pose

    p = sc.problem
    pose = Pose(p.start.x + dx, p.start.y + dy, p.start.phi + dphi)
    pt = pose.generalized(p.rho)
    for spec in sc.specs:
        gap, n_prime = gap_and_normal(p, spec, pose.x, pose.y, pose.phi)
        assert abs(gap - exact_gap(p, spec, pt)) <= 1e-9 * p.size
        assert np.allclose(n_prime, contact_geometry(p, spec, pose).n_prime, atol=1e-12)


@settings(**SETTINGS)
@given(one_contact() | scenarios(n_contacts=1, kinds=["A"]), st.tuples(*[st.floats(-0.3, 0.3)] * 3).map(np.array))
def test_plain_float_scalars_are_the_numpy_geometry(sc: Scenario, dp: np.ndarray) -> None:
    """ContactScalars (the hot paths' plain floats) equal the numpy geometry field by field, on and off the
    C-face, both as built by contact_geometry and as recomputed for a modified ContactGeometry; n_q and v_q
    are the torques of unit normal and tangential forces at c (first principles)."""
    from dataclasses import replace

    (spec,) = sc.specs
    pose = sc.problem.start.from_generalized(sc.p + dp, sc.problem.rho)
    g = contact_geometry(sc.problem, spec, pose)
    p = np.array([pose.x, pose.y])
    t = np.array([g.n[1], -g.n[0]])
    assert g.n_q == pytest.approx(cross2(g.c - p, g.n), abs=1e-12)
    assert g.v_q == pytest.approx(cross2(g.c - p, t), abs=1e-12)
    for geo, mu, rho in ((g, g.mu, g.rho), (replace(g, mu=0.7, rho=2.5), 0.7, 2.5)):
        s = geo.scalars
        assert all(type(x) is float for x in s)
        assert s == pytest.approx((geo.n[0], geo.n[1], geo.r[0], geo.r[1], geo.c[0], geo.c[1], rho, mu,
                                   geo.n_q, geo.v_q), abs=1e-15)
        np.testing.assert_allclose(s.n_prime, geo.n_prime, atol=1e-15)
        np.testing.assert_allclose(s.v_f, geo.v_f, atol=1e-15)
        np.testing.assert_allclose(s.t_r, geo.t_r, atol=1e-15)


def _box_at_table_x(xw: float):
    """The 1 x 0.5 box's corner 0 on the table's top edge (length 10, from x = 5 to x = -5) at x = ``xw``,
    and that contact's geometry."""
    pr = make_problem({
        "mu": 0.3, "mobile": {"vertices": [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]},
        "fixed": [{"vertices": [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]}],
        "start": {"x": 0.0, "y": 0.25, "phi": 0.0}, "goal": {"x": 1.0, "y": 0.25, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})
    from synth.model.problem import Pose

    return contact_geometry(pr, pr.contacts[0], Pose(xw + 0.5, 0.25, 0.0))


@pytest.mark.parametrize("d", [0.01, 0.2])
def test_edge_slack_is_a_length_on_both_sides_of_the_threshold(d: float) -> None:
    """A contact point a distance d [length] past either end of a length-10 edge is inside the edge with a slack
    tol slightly above d and outside with tol slightly below d; the edge parameter is 1 + d/10 (or -d/10)."""
    for xw, param in ((-5.0 - d, 1.0 + d / 10), (5.0 + d, -d / 10)):
        g = _box_at_table_x(xw)
        assert g.edge_length == pytest.approx(10.0) and g.edge_param == pytest.approx(param, abs=1e-12)
        assert g.inside_edge(1.05 * d)
        assert not g.inside_edge(0.95 * d)
        assert not g.inside_edge(0.0)
    mid = _box_at_table_x(1.0)
    assert mid.edge_param == pytest.approx(0.4) and mid.inside_edge(0.0)


def test_edge_ends_are_inside_with_zero_slack() -> None:
    """The two ends of the edge themselves are on it (closed segment) with no slack."""
    assert _box_at_table_x(-5.0).inside_edge(0.0) and _box_at_table_x(5.0).inside_edge(0.0)


def test_edge_slack_must_be_a_non_negative_finite_number() -> None:
    """inside_edge refuses a negative, infinite or non-numeric slack with an InputError naming tol."""
    from synth.errors import InputError

    g = _box_at_table_x(0.0)
    for bad in (-1e-3, math.inf, "0.1"):
        with pytest.raises(InputError, match="tol"):
            g.inside_edge(bad)  # type: ignore[arg-type]
    assert g.inside_edge(1)  # an int is a number
