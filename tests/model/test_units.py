"""Twists, wrenches and physical damping (synth.model.units) against a rigid motion of the polygon, the power a
force does, and the damping law a robot engineer writes (f = D w)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import Pose, Problem, load_problem, synthesize
from synth.model.units import generalized_damping, physical_damping, twist, wrench

ROOT = Path(__file__).resolve().parents[2]
finite = st.floats(-10.0, 10.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite)


@settings(max_examples=60, deadline=None)
@given(v=vec3, phi=st.floats(-math.pi, math.pi), rho=st.floats(0.05, 5.0))
def test_the_twist_is_the_rigid_motion_of_the_object_frame(v, phi, rho):
    """Moving the pose by dt v (generalized) moves the origin of {T} by dt (v_x, v_y) and turns it by dt omega; in
    {T} the origin's velocity has the components along {T}'s axes, R(phi) e_x and R(phi) e_y (finite differences
    of the transformed unit points)."""
    dt = 1e-6
    p = Pose(0.3, -0.2, phi).generalized(rho)
    q = Pose.from_generalized(p + dt * np.asarray(v), rho)
    w = twist(v, rho, phi, "world")
    assert w[2] == pytest.approx((q.phi - phi) / dt, rel=1e-6, abs=1e-6)
    assert w[:2] == pytest.approx([(q.x - 0.3) / dt, (q.y + 0.2) / dt], rel=1e-9, abs=1e-9)
    axes = np.array([[math.cos(phi), math.sin(phi)], [-math.sin(phi), math.cos(phi)]])  # rows: {T}'s x and y axes
    wo = twist(v, rho, phi, "object")
    assert wo[:2] == pytest.approx(axes @ w[:2], abs=1e-12)
    assert wo[2] == w[2]


@settings(max_examples=60, deadline=None)
@given(v=vec3, g=vec3, phi=st.floats(-math.pi, math.pi), rho=st.floats(0.05, 5.0))
def test_a_wrench_does_the_same_power_on_the_twist_as_the_generalized_force(v, g, phi, rho):
    """F . w = g . v in either frame: the wrench and twist describe the same physics as (g, v)."""
    for frame in ("world", "object"):
        f, w = wrench(g, rho, phi, frame), twist(v, rho, phi, frame)
        assert f @ w == pytest.approx(np.dot(g, v), rel=1e-9, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(bt=st.floats(0.1, 100.0), br=st.floats(0.01, 10.0), rho=st.floats(0.05, 5.0), v=vec3)
def test_physical_damping_gives_the_wrench_the_engineer_wrote(bt, br, rho, v):
    """B = S D S makes the generalized force B v the wrench D w of the twist w: f = D w, with D = diag(bt, bt, br)
    in force s/length and force length s/rad; physical_damping inverts it."""
    D = np.diag([bt, bt, br])
    B = generalized_damping(D, rho)
    assert wrench(B @ np.asarray(v), rho) == pytest.approx(D @ twist(v, rho), rel=1e-9, abs=1e-9)
    assert physical_damping(B, rho) == pytest.approx(D, rel=1e-12)


def test_a_problem_with_physical_damping_and_units_behaves_as_its_generalized_twin():
    """[damping] translational/rotational with [units] gives B = diag(bt, bt, br / rho^2), the same command as the
    same problem with that B written out, and the units in its outputs."""
    p = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    kw = {"mobile": p.mobile, "fixed": list(p.fixed), "start": p.start, "goal": p.goal, "mu": p.mu,
          "contacts": list(p.contacts), "rho": p.rho}
    phys = Problem.build(**kw, damping={"translational": 3.0, "rotational": 0.2}, units={"length": "m", "force": "N"})
    plain = Problem.build(**kw, damping=np.diag([3.0, 3.0, 0.2 / p.rho**2]).tolist())
    assert np.allclose(phys.damping, plain.damping, rtol=1e-15)
    assert phys.units.of("length") == "m" and plain.units.of("length") != "m"
    a, b = synthesize(phys), synthesize(plain)
    assert np.allclose(a.v_c, b.v_c, rtol=1e-12, atol=1e-15)


def test_a_command_gives_its_twist_at_its_own_pose():
    """Command.twist(frame) is the twist of v_c at the start's orientation, omega = v_q / rho."""
    p = load_problem(ROOT / "problems" / "peg-in-hole-rotated-20deg.toml")
    c = synthesize(p)
    for frame in ("world", "object"):
        assert np.allclose(c.twist(frame), twist(c.v_c, p.rho, p.start.phi, frame), rtol=0, atol=0)
    assert c.twist()[2] == pytest.approx(c.v_c[2] / p.rho, rel=1e-15)
