"""Scenario perturbations move the contact as stated: rotated normal, shifted point, same reference point."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from synth.certify.scenarios import Scenario, perturb_contact, perturb_state, vertex_scenarios
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import contact_state
from synth.model.problem import Uncertainty

from ..strategies import SETTINGS, scenarios


@settings(**SETTINGS)
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2), st.floats(-0.3, 0.3), st.floats(-0.2, 0.2),
       st.one_of(st.none(), st.floats(0.0, 1.5)))
def test_perturbed_contact_is_the_rotated_and_shifted_contact(sc, theta, delta, mu):
    """The normal turns by theta, c moves by delta along the nominal tangent (n_y, -n_x), c + r (the reference point)
    stays, mu is replaced; the cached plain floats equal those recomputed from the arrays."""
    g = contact_state(sc.problem).contacts[0]
    h = perturb_contact(g, theta, delta, mu)
    turn = math.atan2(g.n[0] * h.n[1] - g.n[1] * h.n[0], g.n @ h.n)
    assert abs(turn - theta) <= 1e-12 and abs(np.linalg.norm(h.n) - 1.0) <= 1e-12
    assert np.allclose(h.c - g.c, delta * np.array([g.n[1], -g.n[0]]), atol=1e-12)
    assert np.allclose(h.c + h.r, g.c + g.r, atol=1e-12)
    assert h.mu == (g.mu if mu is None else mu)
    fresh = ContactGeometry(h.type, h.n, h.psi, h.D, h.gap, h.c, h.r, h.edge_param, h.edge_length, h.rho, h.mu)
    assert np.allclose(tuple(h.scalars), tuple(fresh.scalars), atol=1e-12)


def test_vertex_scenarios_perturb_every_state_and_keep_damping():
    """1 + 2^m scenarios; every perturbed state differs from the nominal one and keeps B (and B^-1)."""
    from synth import load_problem

    pr = load_problem("problems/peg-in-hole-two-contacts.toml")
    s0 = contact_state(pr)
    scen = vertex_scenarios(Uncertainty((0.2, 0.4), 0.01, 0.002), 2)
    assert len(scen) == 1 + 2 ** 5 and scen[0] == Scenario(None, (0.0, 0.0), (0.0, 0.0))
    for sc in scen[1:]:
        st_ = perturb_state(s0, sc)
        assert st_.damping is s0.damping and np.allclose(st_.W, np.linalg.inv(s0.damping))
        assert any(not np.allclose(a.n_prime, b.n_prime) or a.mu != b.mu
                   for a, b in zip(st_.contacts, s0.contacts, strict=True))
