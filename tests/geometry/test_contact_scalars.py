"""The plain-float data of a basic contact (ContactGeometry.scalars) against first principles, on both ways the
geometry is built: filling the frozen dataclass's ``__dict__`` directly (the shipped fast path) and the generic
construction through its ``__init__`` (the fallback used when the dataclass is no longer plain)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from synth.geometry import contact as contact_module
from synth.geometry.contact import ContactGeometry, ContactScalars, contact_geometry

from ..strategies import SETTINGS, Scenario, exact_gap, fd_gradient, fd_velocity, material_point, move, scenarios


def _first_principles(sc: Scenario) -> dict[str, float]:
    """The contact's data from the raw polygons and the rigid motion: the contact point (the mobile vertex moved to
    the pose for type B, the fixed vertex for type A), ``r = (x, y) - c``, the normal and ``n_q`` as the gradient
    of the exact gap in ``(x, y, q)`` (times ``rho`` for ``q``), and ``v_q`` as ``rho`` times the sliding speed
    along ``t = (n_y, -n_x)`` of the material point at ``c`` under a unit ``q`` motion."""
    (spec,) = sc.specs
    pr = sc.problem
    x, y, q = (float(v) for v in sc.p)
    if spec.type == "B":
        c = move(pr.mobile.vertices[spec.mobile_index], x, y, q / pr.rho)
    else:
        c = np.asarray(pr.fixed[spec.fixed].vertices[spec.fixed_index], dtype=float)
    grad = fd_gradient(lambda p: exact_gap(pr, spec, p), sc.p)
    n = grad[:2] / float(np.linalg.norm(grad[:2]))
    t = np.array([n[1], -n[0]])
    slide_q = float(fd_velocity(material_point(pr, c, sc.p), sc.p, np.array([0.0, 0.0, 1.0])) @ t)
    return {"nx": float(n[0]), "ny": float(n[1]), "rx": x - float(c[0]), "ry": y - float(c[1]),
            "cx": float(c[0]), "cy": float(c[1]), "rho": pr.rho, "mu": spec.mu,
            "nq": pr.rho * float(grad[2]), "vq": pr.rho * slide_q}


@pytest.mark.parametrize("direct", [True, False], ids=["direct", "generic-init"])
@settings(**{**SETTINGS, "max_examples": 25})
@given(sc=scenarios(n_contacts=1))
def test_contact_scalars_are_the_first_principles_contact_data(direct: bool, sc: Scenario) -> None:
    """ContactGeometry.scalars holds the normal, lever arm, contact point, rho, mu, n_q = rho d(gap)/dq and
    v_q = rho (sliding speed per unit q-rate) of the rigid motion, whichever way the geometry is built."""
    (spec,) = sc.specs
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(contact_module, "_DIRECT", direct)
        g = contact_geometry(sc.problem, spec)
    assert type(g) is ContactGeometry
    s = g.scalars
    assert type(s) is ContactScalars
    want = _first_principles(sc)
    for name, value in want.items():
        assert getattr(s, name) == pytest.approx(value, abs=1e-7), name
    assert s.n_prime == pytest.approx((want["nx"], want["ny"], want["nq"] / want["rho"]), abs=1e-7)
    assert s.v_f == pytest.approx((want["ny"], -want["nx"], want["vq"] / want["rho"]), abs=1e-7)
    assert s.t_r == pytest.approx((-want["ry"], want["rx"], want["rho"]), abs=1e-7)
    # the array fields of the same instance describe the same contact
    np.testing.assert_allclose(g.n, (want["nx"], want["ny"]), atol=1e-7)
    np.testing.assert_allclose(g.c, (want["cx"], want["cy"]), atol=1e-12)
    np.testing.assert_allclose(g.r, (want["rx"], want["ry"]), atol=1e-12)
    assert abs(g.gap) < 1e-12


def test_shipped_contact_geometry_uses_the_direct_fill() -> None:
    """ContactGeometry is a plain frozen dataclass of exactly the fields the fast path fills, so the fast path is
    the one in use (the generic construction is only the fallback)."""
    assert contact_module._DIRECT is True
