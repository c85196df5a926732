"""Tests of the CasADi gap functions and of C-face / C-edge curvature against first principles."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from synth import ContactGeometry, IllPosedError, c_edge_tangent, contact_geometry
from synth.geometry.symbolic import (
    c_edge_curvature,
    c_face_curvature,
    gap_derivative_function,
    gap_derivatives,
    gap_function,
)
from synth.model.problem import ContactSpec, Problem

from ..strategies import SETTINGS, Scenario, box_problem, cross2, exact_gap, rot, scenarios, solve_xy, unit

OFFSET = st.tuples(*[st.floats(-0.3, 0.3)] * 3).map(np.array)
PAIRS = [("A", "A"), ("A", "B"), ("B", "B")]


def one_contact() -> st.SearchStrategy[Scenario]:
    """Random single-contact scenario."""
    return scenarios(n_contacts=1)


def geometry_at(problem: Problem, spec: ContactSpec, p: np.ndarray) -> ContactGeometry:
    """ContactGeometry of ``spec`` at generalized coordinates ``p``."""
    return contact_geometry(problem, spec, problem.start.from_generalized(p, problem.rho))


def rotation_about_contact(sc: Scenario, alpha: float) -> np.ndarray:
    """Configuration after rotating the mobile object by ``alpha`` about the contact point (exact, on the C-face)."""
    g = contact_geometry(sc.problem, sc.specs[0])
    xy = g.c + rot(alpha) @ g.r
    return np.array([xy[0], xy[1], sc.p[2] + sc.problem.rho * alpha])


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact(), OFFSET)
def test_gap_function_is_exact_signed_distance(sc: Scenario, dp: np.ndarray) -> None:
    """The CasADi gap equals the signed vertex-to-line distance computed from the moved polygons."""
    (spec,) = sc.specs
    f = gap_function(sc.problem, spec)
    for p in (sc.p, sc.p + dp):
        assert float(f(p)) == pytest.approx(exact_gap(sc.problem, spec, p), abs=1e-12)


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact(), OFFSET)
def test_ad_gradient_equals_n_prime_and_finite_differences(sc: Scenario, dp: np.ndarray) -> None:
    """The AD gradient equals ContactGeometry.n_prime and the FD gradient of the exact gap, on and off the C-face."""
    (spec,) = sc.specs
    for p in (sc.p, sc.p + dp):
        _, grad, _ = gap_derivatives(sc.problem, spec, p)
        np.testing.assert_allclose(grad, geometry_at(sc.problem, spec, p).n_prime, atol=1e-12)
        h = 1e-6
        fd = [(exact_gap(sc.problem, spec, p + h * e) - exact_gap(sc.problem, spec, p - h * e)) / (2 * h)
              for e in np.eye(3)]
        np.testing.assert_allclose(grad, fd, atol=1e-7)


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact(), OFFSET)
def test_ad_hessian_equals_finite_differences_of_n_prime(sc: Scenario, dp: np.ndarray) -> None:
    """The AD Hessian is symmetric and equals the central FD Jacobian of ContactGeometry.n_prime."""
    (spec,) = sc.specs
    p = sc.p + dp
    _, _, H = gap_derivatives(sc.problem, spec, p)
    h = 1e-6
    fd = np.column_stack([(geometry_at(sc.problem, spec, p + h * e).n_prime
                           - geometry_at(sc.problem, spec, p - h * e).n_prime) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(H, H.T, atol=1e-12)
    np.testing.assert_allclose(H, fd, atol=1e-7)


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact(), OFFSET)
def test_hessian_closed_forms(sc: Scenario, dp: np.ndarray) -> None:
    """By hand: type B H = diag(0, 0, v_q/rho^2); type A H has H_xq = -n_y/rho, H_yq = n_x/rho, H_qq = -v_q/rho^2."""
    (spec,) = sc.specs
    p = sc.p + dp
    g = geometry_at(sc.problem, spec, p)
    rho = sc.problem.rho
    _, _, H = gap_derivatives(sc.problem, spec, p)
    expected = np.zeros((3, 3))
    if spec.type == "B":
        expected[2, 2] = g.v_q / rho**2
    else:
        expected[0, 2] = expected[2, 0] = -g.n[1] / rho
        expected[1, 2] = expected[2, 1] = g.n[0] / rho
        expected[2, 2] = -g.v_q / rho**2
    np.testing.assert_allclose(H, expected, atol=1e-12)


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact())
def test_face_curvature_along_t_r_matches_rotation_curve(sc: Scenario) -> None:
    """c_face_curvature along t_r is n_hat . gamma'' of the exact rotation about the contact point (arc length, FD)."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    h = 1e-4
    pm, p0, pp = (rotation_about_contact(sc, a) for a in (-h, 0.0, h))
    speed = float(np.linalg.norm(pp - pm)) / (2 * h)
    accel = (pp - 2 * p0 + pm) / h**2
    fd = float(g.n_hat @ accel) / speed**2
    kappa = c_face_curvature(sc.problem, spec, sc.p, g.t_r)
    assert kappa == pytest.approx(fd, abs=1e-5)
    if spec.type == "B":  # by hand: -v_q / (|n'| (r^2 + rho^2))
        r2 = float(g.r @ g.r)
        assert kappa == pytest.approx(-g.v_q / (np.linalg.norm(g.n_prime) * (r2 + sc.problem.rho**2)), abs=1e-12)


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact())
def test_face_curvature_along_ruling_is_zero(sc: Scenario) -> None:
    """The C-face is ruled by straight segments along t_s (Prop. 1): curvature 0, and sliding keeps the exact gap 0."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    assert abs(c_face_curvature(sc.problem, spec, sc.p, g.t_s)) < 1e-12
    assert abs(exact_gap(sc.problem, spec, sc.p + 0.1 * g.t_s)) < 1e-12


@pytest.mark.slow
@settings(**SETTINGS)
@given(one_contact(), st.floats(0, 2 * math.pi))
def test_face_curvature_any_tangent_matches_projected_curve(sc: Scenario, theta: float) -> None:
    """For any tangent d, kappa = n_hat . gamma''/|d|^2 of the curve p + s d + lambda(s) n_hat kept on the C-face."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    e1, e2 = unit(g.t_r), g.t_p
    d = math.cos(theta) * e1 + math.sin(theta) * e2

    def on_face(s: float) -> np.ndarray:
        lam = 0.0
        for _ in range(20):
            q = sc.p + s * d + lam * g.n_hat
            r = exact_gap(sc.problem, spec, q)
            if abs(r) < 1e-16:
                break
            lam -= r / float(np.linalg.norm(g.n_prime))
        return sc.p + s * d + lam * g.n_hat

    h = 1e-4
    accel = (on_face(h) - 2 * on_face(0.0) + on_face(-h)) / h**2
    assert c_face_curvature(sc.problem, spec, sc.p, 2.5 * d) == pytest.approx(float(g.n_hat @ accel), abs=1e-5)
    # a normal component of the direction is ignored
    assert c_face_curvature(sc.problem, spec, sc.p, d + 0.7 * g.n_hat) == pytest.approx(
        c_face_curvature(sc.problem, spec, sc.p, d), abs=1e-12)


def test_face_curvature_rejects_normal_direction() -> None:
    """A direction along the C-face normal has no tangent part: ValueError."""
    p = _box_on_table()
    g = contact_geometry(p, p.contacts[0])
    with pytest.raises(ValueError, match="tangent plane"):
        c_face_curvature(p, p.contacts[0], p.p1, g.n_prime)


def _curvature_of_samples(pts: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangent and curvature vector of a curve sampled at parameters -2h..2h (any parametrization).

    Five-point stencils; with ``gamma'`` and ``gamma''`` with respect to the parameter, the
    arc-length curvature vector is ``(gamma'' - (gamma'' . T) T) / |gamma'|^2``.
    """
    d1 = (pts[0] - 8 * pts[1] + 8 * pts[3] - pts[4]) / (12 * h)
    d2 = (-pts[0] + 16 * pts[1] - 30 * pts[2] + 16 * pts[3] - pts[4]) / (12 * h**2)
    T = unit(d1)
    return T, (d2 - float(d2 @ T) * T) / float(d1 @ d1)


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS)
@settings(**SETTINGS)
@given(st.data())
def test_c_edge_curvature_matches_traced_curve(pair: tuple[str, str], data: st.DataObject) -> None:
    """c_edge_curvature's tangent and curvature vector match finite differences of the C-edge traced by Newton."""
    sc = data.draw(scenarios(kinds=pair, n_contacts=2))
    gi, gj = (contact_geometry(sc.problem, s) for s in sc.specs)
    assume(abs(cross2(gi.n, gj.n)) > 0.2)
    h = 1e-3
    pts = np.array([solve_xy(sc.problem, *sc.pair, sc.p[2] + k * h, sc.p) for k in (-2, -1, 0, 1, 2)])
    T, K = _curvature_of_samples(pts, h)
    t, k = c_edge_curvature(sc.problem, *sc.pair, sc.p, toward=T)
    # T is a fourth-order difference of Newton-traced points (h = 1e-3): its error is h^4 times the curve's fifth
    # derivative, up to about 1e-8 on strongly curved C-edges
    np.testing.assert_allclose(t, T, atol=5e-8)
    scale = 1.0 + float(np.linalg.norm(k))
    np.testing.assert_allclose(k, K, atol=1e-6 * scale)
    assert abs(float(k @ t)) < 1e-10 * scale
    for g in (gi, gj):
        assert abs(float(t @ g.n_prime)) < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS)
@settings(**SETTINGS)
@given(st.data())
def test_c_edge_curvature_tangent_agrees_with_c_edge_tangent(pair: tuple[str, str], data: st.DataObject) -> None:
    """With toward = p2 - p1 the tangent is c_edge_tangent's; without toward it is unit(grad_i x grad_j)."""
    sc = data.draw(scenarios(kinds=pair, n_contacts=2))
    gi, gj = (contact_geometry(sc.problem, s) for s in sc.specs)
    raw = np.cross(gi.n_prime, gj.n_prime)
    toward = sc.problem.p2 - sc.problem.p1
    assume(float(np.linalg.norm(raw)) > 1e-3 and abs(float(unit(raw) @ toward)) > 1e-3)
    t, k = c_edge_curvature(sc.problem, *sc.pair, sc.p, toward=toward)
    np.testing.assert_allclose(t, c_edge_tangent(gi, gj, toward), atol=1e-12)
    t0, k0 = c_edge_curvature(sc.problem, *sc.pair, sc.p)
    np.testing.assert_allclose(t0, unit(raw), atol=1e-12)
    np.testing.assert_allclose(k0, k, atol=1e-9 * (1 + float(np.linalg.norm(k))))


def _box_on_table() -> Problem:
    table = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
    return box_problem([table], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
                                 {"type": "B", "mobile_vertex": 1, "fixed": 0, "fixed_edge": 2}],
                       (0.0, 0.25, 0.0), (1.0, 0.25, 0.0))


def test_box_on_table_c_edge_is_straight() -> None:
    """Box flat on a table: the C-edge is the straight sliding line, so its curvature vector is zero."""
    p = _box_on_table()
    t, k = c_edge_curvature(p, p.contacts[0], p.contacts[1], p.p1, toward=p.p2 - p.p1)
    np.testing.assert_allclose(t, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(k, 0.0, atol=1e-15)


def test_c_edge_curvature_degenerate_raises() -> None:
    """Corners at the same height between parallel walls make the C-faces tangent: IllPosedError."""
    p = box_problem([[[-1.0, -1.0], [0.8, -1.0], [0.8, 1.0], [-1.0, 1.0]],
                     [[1.8, -1.0], [3.0, -1.0], [3.0, 1.0], [1.8, 1.0]]],
                    [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 1},
                     {"type": "B", "mobile_vertex": 1, "fixed": 1, "fixed_edge": 3}],
                    (1.3, 0.0, 0.0), (1.3, 0.5, 0.0))
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        c_edge_curvature(p, p.contacts[0], p.contacts[1], p.p1)
    q = _box_on_table()
    with pytest.raises(IllPosedError, match="orthogonal"):
        c_edge_curvature(q, q.contacts[0], q.contacts[1], q.p1, toward=np.array([0.0, 1.0, 0.0]))


def test_derivative_function_shapes_and_bad_input() -> None:
    """The CasADi functions take a 3x1 configuration; gap_derivatives returns (float, (3,), (3, 3)); bad p raises."""
    p = _box_on_table()
    spec = p.contacts[0]
    f = gap_function(p, spec)
    assert f.size_in(0) == (3, 1) and f.size_out(0) == (1, 1)
    F = gap_derivative_function(p, spec)
    assert [F.size_out(i) for i in range(3)] == [(1, 1), (3, 1), (3, 3)]
    g, grad, H = gap_derivatives(p, spec, p.p1)
    assert isinstance(g, float) and grad.shape == (3,) and H.shape == (3, 3)
    with pytest.raises(ValueError, match="3 finite numbers"):
        gap_derivatives(p, spec, [0.0, 1.0])


def test_import_synth_does_not_import_casadi() -> None:
    """`import synth` (and synth.geometry.symbolic) leaves casadi unimported until a symbolic function is called."""
    code = "import sys, synth, synth.geometry.symbolic; assert 'casadi' not in sys.modules, 'casadi imported'"
    subprocess.run([sys.executable, "-c", code], check=True)
