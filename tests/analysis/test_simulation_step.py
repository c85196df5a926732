"""One control step of the simulation at the thresholds that decide it: the jam speed, the penetration at which a
step is shortened to the impact, and the projection back onto the maintained contacts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synth import make_problem
from synth.analysis.simulation import _project, simulate
from synth.geometry.contact import contact_geometry
from synth.model.problem import Pose

from ..strategies import exact_gap

BOX = [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _box(y: float, phi: float = 0.0, contacts=None):
    """The 1 x 0.5 box above (or on) the table, its goal 3 to the right."""
    data = {"mu": 0.3, "mobile": {"vertices": BOX}, "fixed": [{"vertices": TABLE}],
            "start": {"x": 0.0, "y": y, "phi": phi}, "goal": {"x": 3.0, "y": y, "phi": 0.0}}
    if contacts is not None:
        data["contacts"] = contacts
    return make_problem(data)


@pytest.mark.parametrize(("k", "jammed"), [(2e-9, False), (1e-6, False), (1e-3, False), (0.5e-9, True), (0.0, True)])
def test_jam_threshold_is_a_billionth_of_the_commanded_speed(k, jammed):
    """A free object commanded at k times the problem's speed moves at exactly that speed (no contact): it is
    jammed when k <= 1e-9 and keeps moving (until the step limit) when k is above, however slowly."""
    pr = _box(1.0)
    res = simulate(pr, "constant", v_c=np.array([k * pr.command.speed, 0.0, 0.0]), max_steps=3)
    assert res.reason == ("jammed" if jammed else "step-limit"), res.message
    assert len(res.steps) == (1 if jammed else 3)
    assert np.allclose(res.steps[0].v_o, [k * pr.command.speed, 0.0, 0.0], rtol=1e-12, atol=0)


@pytest.mark.parametrize("overshoot", [0.4, 0.6, 1e3])
def test_a_step_is_shortened_only_when_it_would_penetrate_more_than_half_the_tolerance(overshoot):
    """Falling a distance d onto the table in one step of length d + overshoot tol: an overshoot below half the
    geometric tolerance is taken whole (that penetration remains), one above it is cut back to the moment the
    penetration reaches tol / 2."""
    d = 0.01
    pr = _box(0.25 + d)
    tol = pr.tol
    dt = d + overshoot * tol
    res = simulate(pr, "constant", v_c=np.array([0.0, -1.0, 0.0]), dt=dt, max_steps=5)
    assert res.reason == "jammed", res.message
    landed = res.steps[1]
    depth = 0.25 - landed.pose.y  # the box's bottom face below the table's top
    assert landed.penetration == pytest.approx(depth, abs=1e-15)
    if overshoot < 0.5:
        assert landed.t == pytest.approx(dt, rel=1e-12)
        assert depth == pytest.approx(overshoot * tol, rel=1e-6)
    else:
        assert 0.5 * tol * (1 - 1e-6) <= depth <= 0.5 * tol
        assert landed.t == pytest.approx(d + 0.5 * tol, rel=1e-9)
    assert res.max_penetration <= 0.5 * tol


@pytest.mark.parametrize("off", [1e-3, 1e-5, -2e-4])
def test_projection_lands_on_the_contact_to_round_off(off):
    """From a pose off the C-face of a tilted corner contact, the Newton projection gives a pose whose exact gap is
    below 1e-13 of the size, moved along n' (the minimum-norm correction, to first order in the offset)."""
    phi = 0.3
    c, s = math.cos(phi), math.sin(phi)
    v0 = np.array([c * -0.5 - s * -0.25, s * -0.5 + c * -0.25])
    pr = make_problem({"mu": 0.3, "mobile": {"vertices": BOX}, "fixed": [{"vertices": TABLE}],
                       "start": {"x": float(-v0[0]), "y": float(-v0[1]), "phi": phi},
                       "goal": {"x": 3.0, "y": float(-v0[1]), "phi": phi},
                       "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})
    (spec,) = pr.contacts
    p0 = pr.start.generalized(pr.rho)
    g = contact_geometry(pr, spec)
    start = p0 + np.array([0.3 * off, off, 5 * off])  # off the face, and rotated: the gap is nonlinear
    assert abs(exact_gap(pr, spec, start)) > 0.5 * abs(off)
    p = _project(pr, [spec], start)
    assert abs(exact_gap(pr, spec, p)) <= 1e-13 * pr.size
    step = p - start
    n1 = contact_geometry(pr, spec, Pose.from_generalized(start, pr.rho)).n_prime
    assert float(np.linalg.norm(np.cross(step, n1))) <= 0.05 * float(np.linalg.norm(step) * np.linalg.norm(n1))
    assert g.gap == pytest.approx(0.0, abs=1e-15)


def test_projection_onto_two_contacts_zeroes_both_gaps():
    """A box lifted and tilted off the table's face is projected back onto both of its bottom corners' contacts."""
    specs = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
             {"type": "B", "mobile_vertex": 1, "fixed": 0, "fixed_edge": 2}]
    pr = _box(0.25, 0.0, specs)
    p = _project(pr, list(pr.contacts), np.array([0.1, 0.25 + 1e-3, 2e-3]))
    for spec in pr.contacts:
        assert abs(exact_gap(pr, spec, p)) <= 1e-13 * pr.size
    assert p[0] == pytest.approx(0.1, abs=1e-12)  # the correction is normal to both faces: no sideways move
