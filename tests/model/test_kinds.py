"""The contact kinds' own geometry (synth.model.kinds): the gap expression, the ruling point and the orientations where
the C-face exists, each against the rigid motion of the raw polygons (tests/strategies.py), never against the kinds'
other formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth.geometry.contact import basic_contact
from synth.model.kinds import KINDS
from synth.model.problem import Pose
from tests.strategies import SETTINGS, exact_gap, fd_gradient, move, outward, pose_of, rot, scenarios


def _gap_expression(problem, spec, p):
    """The kind's gap expression evaluated on floats at generalized coordinates ``p``."""
    x, y, phi = pose_of(p, problem.rho)
    return KINDS[spec.type].gap_expression(problem.mobile, problem.fixed[spec.fixed], spec.mobile_index,
                                           spec.fixed_index, x, y, math.cos(phi), math.sin(phi))


@pytest.mark.parametrize("kind", ["A", "B"])
@given(data=st.data())
@settings(**SETTINGS)
def test_gap_expression_is_the_signed_distance_and_its_gradient_the_generalized_normal(kind, data):
    """At the start and at poses moved off it, the gap expression (on floats) is the signed distance of the contact
    vertex from the contact edge's line, and its finite-difference gradient in (x, y, q) is n' = (n_x, n_y, n_q/rho)
    of the contact's geometry."""
    sc = data.draw(scenarios(kinds=kind))
    pr, spec = sc.problem, sc.specs[0]
    off = np.array([data.draw(st.floats(-0.3, 0.3)) for _ in range(3)])
    for p in (pr.p1, pr.p1 + off):
        assert _gap_expression(pr, spec, p) == pytest.approx(exact_gap(pr, spec, p), abs=1e-12 * pr.size)
        g = basic_contact(pr.mobile, pr.fixed[spec.fixed], kind, spec.mobile_index, spec.fixed_index,
                          Pose(*pose_of(p, pr.rho)), pr.rho, spec.mu)
        grad = fd_gradient(lambda v: _gap_expression(pr, spec, v), p)
        assert grad == pytest.approx(np.array(g.n_prime), abs=1e-6)
        assert g.gap == pytest.approx(exact_gap(pr, spec, p), abs=1e-12 * pr.size)


@pytest.mark.parametrize("kind", ["A", "B"])
@given(data=st.data())
@settings(**SETTINGS)
def test_the_ruling_point_puts_the_contact_point_at_its_edge_parameter(kind, data):
    """At any orientation and edge parameter s, the kind's ruling point is a pose of the C-face (exact gap zero) at
    which the contact point lies at parameter s of the contact edge, measured on the rigidly moved polygons."""
    sc = data.draw(scenarios(kinds=kind))
    pr, spec = sc.problem, sc.specs[0]
    phi = data.draw(st.floats(-math.pi, math.pi))
    s = data.draw(st.sampled_from([0.0, 0.3, 1.0]))
    fixed = pr.fixed[spec.fixed]
    x, y = KINDS[kind].ruling_point(pr.mobile, fixed, spec.mobile_index, spec.fixed_index, phi, s)
    p = np.array([x, y, pr.rho * phi])
    assert exact_gap(pr, spec, p) == pytest.approx(0.0, abs=1e-12 * pr.size)
    mob, fix = pr.mobile.vertices, fixed.vertices
    if kind == "B":  # the mobile vertex at a + s (b - a) on the fixed edge
        a, b = fix[spec.fixed_index], fix[(spec.fixed_index + 1) % len(fix)]
        c = move(mob[spec.mobile_index], x, y, phi)
    else:  # the fixed vertex at a + s (b - a) on the moved mobile edge
        a = move(mob[spec.mobile_index], x, y, phi)
        b = move(mob[(spec.mobile_index + 1) % len(mob)], x, y, phi)
        c = fix[spec.fixed_index]
    assert c == pytest.approx(a + s * (b - a), abs=1e-12 * pr.size)


def _adjacent_edges_clear(pr, spec, phi):
    """Def. 3 on the raw polygons at orientation ``phi``, per adjacent edge ``d``: its clearance (type B: the mobile
    edge leaving the contact vertex, rotated by ``phi``, along the fixed edge's outward normal; type A: the fixed edge
    leaving the fixed vertex, away from the moved mobile edge), positive when clear, and ``|d|``."""
    mob, fix = pr.mobile.vertices, pr.fixed[spec.fixed].vertices
    if spec.type == "B":
        v, k = mob, spec.mobile_index
        n = outward(fix[spec.fixed_index], fix[(spec.fixed_index + 1) % len(fix)])
        ds = [rot(phi) @ (v[k - 1] - v[k]), rot(phi) @ (v[(k + 1) % len(v)] - v[k])]
        return [(float(n @ d), float(np.linalg.norm(d))) for d in ds]
    k, m = spec.mobile_index, spec.fixed_index
    n = -(rot(phi) @ outward(mob[k], mob[(k + 1) % len(mob)]))  # from the fixed vertex into the mobile object
    ds = [fix[m - 1] - fix[m], fix[(m + 1) % len(fix)] - fix[m]]
    return [(-float(n @ d), float(np.linalg.norm(d))) for d in ds]


@pytest.mark.parametrize("kind", ["A", "B"])
@given(data=st.data())
@settings(**SETTINGS)
def test_adjacency_centers_are_where_each_adjacent_edge_points_straight_off_the_contact(kind, data):
    """For each adjacent edge d_k, its clearance (Def. 3) at every orientation is |d_k| cos(phi - c_k): the kind's
    centers c_k are the orientations where the edge points straight away from the other object."""
    sc = data.draw(scenarios(kinds=kind))
    pr, spec = sc.problem, sc.specs[0]
    centers = KINDS[kind].adjacency_centers(pr.mobile, pr.fixed[spec.fixed], spec.mobile_index, spec.fixed_index)
    assert len(centers) == 2
    for phi in np.linspace(-math.pi, math.pi, 37):
        clear = _adjacent_edges_clear(pr, spec, float(phi))
        for c, (w, length) in zip(centers, clear, strict=True):
            assert w == pytest.approx(length * math.cos(float(phi) - c), abs=1e-12 * pr.size), (phi, c)
