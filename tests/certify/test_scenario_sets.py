"""The uncertainty set's scenarios from first principles: the box's vertices are the sign combinations of its
half-widths, samples are reproducible and fill the box, and a perturbed contact is the nominal one with its normal
turned by an explicit rotation matrix, its point shifted along the nominal tangent and its lever arm recomputed."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from synth.certify.scenarios import (
    Scenario,
    perturb_contact,
    perturb_state,
    sample_scenarios,
    vertex_contacts,
    vertex_scenarios,
)
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose, Uncertainty

from ..strategies import Array, rot

RHO = 0.7

#: A contact: kind, normal angle psi, contact point c, lever arm r, mu.
Spec = tuple[str, float, tuple[float, float], tuple[float, float], float]

#: Generic contacts: no normal along an axis, contact points and lever arms whose sum c + r is not exact in floats.
GENERIC: list[Spec] = [("B", 0.4, (0.1, 0.7), (0.2, -0.3), 0.35), ("A", 2.3, (-0.45, 0.15), (0.3, 0.6), 0.25),
           ("B", -1.9, (0.9, -0.2), (-0.7, 0.1), 0.5)]


def _contact(kind: str, psi: float, c: tuple[float, float], r: tuple[float, float], mu: float) -> ContactGeometry:
    """A contact with normal (cos psi, sin psi) at point c, lever arm r, closed (gap 0)."""
    n = np.array((math.cos(psi), math.sin(psi)))
    cc, rr = np.array(c), np.array(r)
    return ContactGeometry(kind, n, psi, float(n @ (cc + rr)), 0.0, cc, rr, 0.3, 2.0, RHO, mu)


def _state(k: int, *, with_w: bool = False) -> ContactState:
    """A state of the first ``k`` generic contacts with a non-diagonal damping matrix."""
    gs = tuple(_contact(*a) for a in GENERIC[:k])
    damping = np.array([[2.0, 0.3, 0.1], [0.3, 1.5, -0.2], [0.1, -0.2, 1.2]])
    pose = Pose(0.3, -0.1, 0.2)
    if with_w:
        return ContactState.with_inverse(gs, damping, pose, RHO, np.linalg.inv(damping))
    return ContactState(gs, damping, pose, RHO)


def _expected(g: ContactGeometry, theta: float, delta: float) -> tuple[Array, Array, Array]:
    """Normal R(theta) n, point c + delta (n_y, -n_x), lever arm (c + r) - c' of the perturbed contact, by hand."""
    n2 = rot(theta) @ g.n
    c2 = g.c + delta * np.array([g.n[1], -g.n[0]])
    return n2, c2, (g.c + g.r) - c2


@pytest.mark.parametrize("theta", [0.3, -0.3, 0.01, -1.2])
@pytest.mark.parametrize("delta", [0.0, 0.05, -0.2])
@pytest.mark.parametrize("spec", GENERIC)
def test_perturbed_contact_is_rotated_by_theta_and_shifted_along_the_tangent(spec: Spec, theta: float,
                                                                              delta: float) -> None:
    """The normal is R(theta) n (unit, turned by theta), c' = c + delta t, r' = (c + r) - c', n_q, v_q by hand."""
    g = _contact(*spec)
    h = perturb_contact(g, theta, delta, None)
    n2, c2, r2 = _expected(g, theta, delta)
    assert np.allclose(h.n, n2, rtol=0.0, atol=1e-15) and abs(np.linalg.norm(h.n) - 1.0) <= 1e-15
    turn = math.atan2(g.n[0] * h.n[1] - g.n[1] * h.n[0], float(g.n @ h.n))
    assert abs(turn - theta) <= 1e-14
    assert abs(math.remainder(h.psi - (g.psi + theta), 2 * math.pi)) <= 1e-14
    assert abs(h.psi - math.atan2(h.n[1], h.n[0])) <= 1e-15
    assert np.allclose(h.c, c2, rtol=0.0, atol=1e-15) and np.allclose(h.r, r2, rtol=0.0, atol=1e-15)
    assert abs(float(np.linalg.norm(h.c - g.c)) - abs(delta)) <= 1e-15
    assert np.allclose(h.c + h.r, g.c + g.r, rtol=0.0, atol=1e-15)
    nq, vq = n2[0] * r2[1] - n2[1] * r2[0], n2[0] * r2[0] + n2[1] * r2[1]
    sc = h.scalars
    assert np.allclose((sc.nx, sc.ny), n2, rtol=0.0, atol=1e-15)
    assert np.allclose((sc.cx, sc.cy), c2, rtol=0.0, atol=1e-15)
    assert np.allclose((sc.rx, sc.ry), r2, rtol=0.0, atol=1e-15)
    assert abs(sc.nq - nq) <= 1e-15 and abs(sc.vq - vq) <= 1e-15
    assert abs(h.n_q - nq) <= 1e-15 and abs(h.v_q - vq) <= 1e-15
    assert sc.rho == RHO and sc.mu == g.mu and h.mu == g.mu
    assert h.type == g.type and h.rho == g.rho and h.gap == g.gap and h.edge_length == g.edge_length


@pytest.mark.parametrize("spec", GENERIC)
def test_each_perturbation_alone_changes_only_its_own_part(spec: Spec) -> None:
    """An angle alone keeps c and mu, delta alone keeps n and mu, mu alone keeps n, c and r; mu is replaced exactly."""
    g = _contact(*spec)
    a = perturb_contact(g, 0.2, 0.0, None)
    assert np.array_equal(a.c, g.c) and a.mu == g.mu and a.scalars.mu == g.mu
    assert np.allclose(a.r, g.r, rtol=0.0, atol=1e-15) and not np.allclose(a.n, g.n)
    b = perturb_contact(g, 0.0, 0.1, None)
    assert np.array_equal(b.n, g.n) and b.mu == g.mu and abs(b.psi - g.psi) <= 1e-15
    assert np.allclose(b.c, g.c + 0.1 * np.array([g.n[1], -g.n[0]]), rtol=0.0, atol=1e-15)
    for mu in (0.0, 0.8, 3.0):
        m = perturb_contact(g, 0.0, 0.0, mu)
        assert m.mu == mu and m.scalars.mu == mu and isinstance(m.mu, float)
        assert np.array_equal(m.n, g.n) and np.array_equal(m.c, g.c)
        assert np.allclose(m.r, g.r, rtol=0.0, atol=1e-15)
        assert np.allclose(tuple(m.scalars)[:6], tuple(g.scalars)[:6], rtol=0.0, atol=1e-15)
    both = perturb_contact(g, -0.1, -0.05, 0.6)
    n2, c2, r2 = _expected(g, -0.1, -0.05)
    assert both.mu == 0.6 and np.allclose(np.r_[both.n, both.c, both.r], np.r_[n2, c2, r2], rtol=0.0, atol=1e-15)


def test_zero_perturbation_is_the_contact_itself() -> None:
    """No angle, no shift and mu None: the same contact object (its own n and r, no recomputation)."""
    for spec in GENERIC:
        g = _contact(*spec)
        assert perturb_contact(g, 0.0, 0.0, None) is g
        assert perturb_contact(g, 1e-300, 0.0, None) is not g


def test_perturbed_state_perturbs_each_contact_by_its_own_angle_and_shift() -> None:
    """Contact k gets theta_k and delta_k, all get the common mu; pose, rho, B and the known B^-1 are kept."""
    for with_w in (False, True):
        s0 = _state(3, with_w=with_w)
        sc = Scenario(0.45, (0.1, -0.25, 0.0), (0.0, 0.03, -0.07))
        s1 = perturb_state(s0, sc)
        assert len(s1.contacts) == 3
        for k, (g, h) in enumerate(zip(s0.contacts, s1.contacts, strict=True)):
            n2, c2, r2 = _expected(g, sc.theta[k], sc.delta[k])
            assert np.allclose(np.r_[h.n, h.c, h.r], np.r_[n2, c2, r2], rtol=0.0, atol=1e-15)
            assert h.mu == 0.45 and h.scalars.mu == 0.45
        assert s1.pose == s0.pose and s1.rho == s0.rho and s1.damping is s0.damping
        assert np.allclose(s1.W @ s0.damping, np.eye(3), atol=1e-14)
        if with_w:
            assert s1.W is s0.W
        keep = perturb_state(s0, Scenario(None, (0.0, 0.2, 0.0), (0.0, 0.0, 0.0)))
        assert keep.contacts[0] is s0.contacts[0] and keep.contacts[2] is s0.contacts[2]
        assert [h.mu for h in keep.contacts] == [g.mu for g in s0.contacts]


def _box(u: Uncertainty, k: int) -> list[tuple[float, float]]:
    """Per coordinate (mu, theta_1..k, delta_1..k) the interval (lo, hi); a zero-width mu interval is none."""
    mu = u.mu if u.mu is not None and u.mu[0] < u.mu[1] else (math.nan, math.nan)
    return [mu] + [(-u.normal_angle, u.normal_angle)] * k + [(-u.position, u.position)] * k


UNCERTAINTIES = [Uncertainty((0.2, 0.4), 0.01, 0.002), Uncertainty(None, 0.05, 0.0), Uncertainty(None, 0.0, 0.03),
                 Uncertainty((0.1, 0.5), 0.0, 0.0), Uncertainty((0.3, 0.3), 0.02, 0.0),
                 Uncertainty((0.3, 0.3), 0.0, 0.01), Uncertainty((0.2, 0.6), 0.0, 0.01), Uncertainty(None, 0.04, 0.02),
                 Uncertainty((0.3, 0.3), 0.0, 0.0), Uncertainty(None, 0.0, 0.0)]


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("u", UNCERTAINTIES)
def test_vertices_are_the_sign_combinations_of_the_half_widths(u: Uncertainty, k: int) -> None:
    """Nominal first, then the 2^m distinct sign combinations of the m nonzero half-widths, each on the boundary."""
    scen = vertex_scenarios(u, k)
    assert scen[0] == Scenario(None, (0.0,) * k, (0.0,) * k) and scen[0].is_nominal
    box = _box(u, k)
    wide = [i for i, (lo, hi) in enumerate(box) if lo < hi]
    choices = [(lo, hi) if i in wide else ((None,) if i == 0 else (0.0,)) for i, (lo, hi) in enumerate(box)]
    expected = {(p[0], tuple(p[1:1 + k]), tuple(p[1 + k:])) for p in itertools.product(*choices)}
    if not wide:
        expected = set()
    got = [(sc.mu, sc.theta, sc.delta) for sc in scen[1:]]
    assert len(got) == len(set(got)) == (2 ** len(wide) if wide else 0)
    assert set(got) == expected
    for sc in scen[1:]:
        assert not sc.is_nominal and len(sc.theta) == len(sc.delta) == k
        assert all(abs(t) == u.normal_angle for t in sc.theta) and all(abs(d) == u.position for d in sc.delta)
    assert vertex_scenarios(None, k) == [Scenario(None, (0.0,) * k, (0.0,) * k)]


@pytest.mark.parametrize("u", [Uncertainty((0.2, 0.4), 0.01, 0.002), Uncertainty((0.05, 0.9), 0.3, 0.1)])
def test_samples_are_reproducible_inside_the_vertex_hull_and_reach_both_ends(u: Uncertainty) -> None:
    """Same seed, same samples; each inside the box spanned by the vertices; every coordinate nears both ends."""
    k, n = 2, 400
    a = sample_scenarios(u, k, n, np.random.default_rng(11))
    assert a == sample_scenarios(u, k, n, np.random.default_rng(11))
    assert a != sample_scenarios(u, k, n, np.random.default_rng(12))
    assert len(a) == n
    pts = np.array([(sc.mu, *sc.theta, *sc.delta) for sc in a])
    verts = np.array([(sc.mu, *sc.theta, *sc.delta) for sc in vertex_scenarios(u, k)[1:]])
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    assert np.all(pts >= lo) and np.all(pts <= hi)
    box = np.array(_box(u, k))
    assert np.array_equal(lo, box[:, 0]) and np.array_equal(hi, box[:, 1])
    width = hi - lo
    assert np.all(pts.min(axis=0) <= lo + 0.02 * width) and np.all(pts.max(axis=0) >= hi - 0.02 * width)
    assert np.all(np.abs(pts.mean(axis=0) - (lo + hi) / 2) <= 0.1 * width)


def test_samples_are_nominal_in_every_coordinate_without_uncertainty() -> None:
    """No set: nominal mu and zero errors; mu None or a zero half-width: that coordinate stays nominal."""
    rng = np.random.default_rng(5)
    for sc in sample_scenarios(None, 2, 20, rng):
        assert sc.is_nominal and sc.theta == (0.0, 0.0) and sc.delta == (0.0, 0.0)
    for sc in sample_scenarios(Uncertainty(None, 0.1, 0.0), 2, 50, rng):
        assert sc.mu is None and sc.delta == (0.0, 0.0) and all(0 < abs(t) <= 0.1 for t in sc.theta)
    for sc in sample_scenarios(Uncertainty(None, 0.0, 0.05), 2, 50, rng):
        assert sc.mu is None and sc.theta == (0.0, 0.0) and all(0 < abs(d) <= 0.05 for d in sc.delta)
    assert sample_scenarios(Uncertainty((0.1, 0.2), 0.1, 0.1), 2, 0, rng) == []


@pytest.mark.parametrize("u", [Uncertainty((0.2, 0.4), 0.1, 0.05), Uncertainty(None, 0.2, 0.0),
                               Uncertainty(None, 0.0, 0.1), Uncertainty((0.3, 0.6), 0.0, 0.0), None])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_vertex_contacts_are_the_hand_rotated_and_shifted_contacts(u: Uncertainty | None, k: int) -> None:
    """Column j: R(theta) n, lever (c + r) - (c + delta t), scenario mu or the nominal one; unperturbed: own n, r."""
    state = _state(k)
    scen = vertex_scenarios(u, k)
    nx, ny, rx, ry, mu = vertex_contacts(state, u)
    for a in (nx, ny, rx, ry, mu):
        assert a.shape == (k, len(scen))
    for j, sc in enumerate(scen):
        for kk, g in enumerate(state.contacts):
            n2, _, r2 = _expected(g, sc.theta[kk], sc.delta[kk])
            assert np.allclose((nx[kk, j], ny[kk, j]), n2, rtol=0.0, atol=1e-15)
            assert np.allclose((rx[kk, j], ry[kk, j]), r2, rtol=0.0, atol=1e-15)
            assert mu[kk, j] == (g.mu if sc.mu is None else sc.mu)
            if sc.theta[kk] == 0.0 and sc.delta[kk] == 0.0 and sc.mu is None:
                assert (nx[kk, j], ny[kk, j], rx[kk, j], ry[kk, j]) == (g.n[0], g.n[1], g.r[0], g.r[1])


def test_unperturbed_lever_arm_is_not_recomputed() -> None:
    """The fixture is meaningful: (c + r) - c differs from r in floats, so 'own r' is a real requirement."""
    g = _contact(*GENERIC[0])
    assert (g.c[0] + g.r[0]) - g.c[0] != g.r[0]
