"""The twists and wrenches of a command's JSON form at tilted poses (phi != 0), against the rigid motion of the
body and the contact forces computed from the problem's polygons.

A generalized velocity ``v = (v_x, v_y, v_q)`` moves the body along ``(x, y, phi)(t) = (x, y, phi) + t (v_x, v_y,
v_q / rho)``; its material points then have world positions ``(x, y) + R(phi) b``. The world twist is the velocity
of the material point at the origin of {T} with the body's angular rate; the object twist is that velocity resolved
along the body's own axes (the world directions of the material segments (0, 0)-(1, 0) and (0, 0)-(0, 1)). The
world wrench is the resultant of the contact forces ``lam_n n + lam_t t`` (``t = (n_y, -n_x)``) applied at the
contact points, with its moment about the origin of {T}.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from synth import closed_form_command, load_problem
from synth.model.problem import Pose, Problem

ROOT = Path(__file__).resolve().parents[2]
#: Problems whose start pose is tilted (phi != 0): one type-B, one type-A, a steep one and one with two contacts.
TILTED = ["corner-on-table-tilted", "box-tipping-over-table-edge", "ladder-against-wall",
          "peg-in-hole-rotated-20deg"]


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _material_point(pose: Pose, b: np.ndarray) -> np.ndarray:
    """World position of the body point with {T} coordinates ``b``."""
    return np.array([pose.x, pose.y]) + _rot(pose.phi) @ b


def _moved(pose: Pose, v: np.ndarray, rho: float, t: float) -> Pose:
    return Pose(pose.x + t * v[0], pose.y + t * v[1], pose.phi + t * v[2] / rho)


def _rigid_twists(pose: Pose, v: np.ndarray, rho: float) -> tuple[dict[str, float], dict[str, float]]:
    """The (world, object) twists of the motion ``v`` from central differences of material points' positions."""
    h = 1e-5

    def vel(b: np.ndarray) -> np.ndarray:
        return (_material_point(_moved(pose, v, rho, h), b) - _material_point(_moved(pose, v, rho, -h), b)) / (2 * h)

    o, e1, e2 = np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0])
    u0 = vel(o)
    # omega from two material points: u_e1 - u_0 = omega k x (w_e1 - w_0)
    w = _material_point(pose, e1) - _material_point(pose, o)
    du = vel(e1) - u0
    omega = float(w[0] * du[1] - w[1] * du[0]) / float(w @ w)
    a1, a2 = w, _material_point(pose, e2) - _material_point(pose, o)  # the body's axes, in {W}
    world = {"v_x": float(u0[0]), "v_y": float(u0[1]), "omega_rad_s": omega}
    obj = {"v_x": float(u0 @ a1), "v_y": float(u0 @ a2), "omega_rad_s": omega}
    return world, obj


def _contacts(pr: Problem, pose: Pose) -> list[tuple[np.ndarray, np.ndarray]]:
    """(contact point, unit normal pushing the object) of each listed contact, from the polygons (conventions.md)."""
    out = []
    W = np.asarray(pr.mobile.vertices, dtype=float)
    for spec in pr.contacts:
        F = np.asarray(pr.fixed[spec.fixed].vertices, dtype=float)
        if spec.type == "B":  # a mobile vertex on a fixed edge: that edge's outward normal
            c = _material_point(pose, W[spec.mobile_index])
            k = spec.fixed_index
            d = F[(k + 1) % len(F)] - F[k]
            n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
            assert abs(float(n @ (c - F[k]))) < 1e-9  # the vertex is on the edge's line
        else:  # a mobile edge on a fixed vertex: minus the mobile edge's outward normal, in {W}
            c = F[spec.fixed_index]
            k = spec.mobile_index
            d = W[(k + 1) % len(W)] - W[k]
            n = -(_rot(pose.phi) @ (np.array([d[1], -d[0]]) / np.linalg.norm(d)))
            assert abs(float(n @ (c - _material_point(pose, W[k])))) < 1e-9  # the vertex is on the edge's line
        out.append((c, n))
    return out


@pytest.fixture(scope="module", params=TILTED)
def tilted(request: Any) -> tuple[Problem, Any]:
    pr = load_problem(ROOT / "problems" / f"{request.param}.toml")
    assert pr.start.phi != 0.0
    return pr, closed_form_command(pr)


def _assert_twist(got: dict[str, float], want: dict[str, float]) -> None:
    assert set(got) == set(want)
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=1e-8, abs=1e-9)


def test_command_twists_are_the_rigid_motion_of_the_body(tilted: tuple[Problem, Any]) -> None:
    """The command's world and object twists are the velocity of the body's reference point and its angular rate
    when it moves along v_c from the tilted start: in {W}, and resolved along the body's own axes."""
    pr, cmd = tilted
    d = cmd.to_dict()
    world, obj = _rigid_twists(pr.start, np.asarray(cmd.v_c), pr.rho)
    _assert_twist(d["twist_world"], world)
    _assert_twist(d["twist_object"], obj)
    assert list(cmd.twist("world")) == pytest.approx(list(world.values()), rel=1e-8, abs=1e-9)
    assert list(cmd.twist("object")) == pytest.approx(list(obj.values()), rel=1e-8, abs=1e-9)


def test_predicted_twists_are_the_rigid_motion_of_the_body(tilted: tuple[Problem, Any]) -> None:
    """Each predicted solution's world and object twists are those of the rigid motion along its v_o."""
    pr, cmd = tilted
    sols = cmd.to_dict()["predicted"]["solutions"]
    assert len(sols) == len(cmd.predicted.solutions) >= 1
    for sd, s in zip(sols, cmd.predicted.solutions, strict=True):
        world, obj = _rigid_twists(pr.start, np.asarray(s.v_o), pr.rho)
        _assert_twist(sd["twist_world"], world)
        _assert_twist(sd["twist_object"], obj)


def test_world_wrench_is_the_resultant_of_the_contact_forces(tilted: tuple[Problem, Any]) -> None:
    """Each predicted solution's world wrench is the sum of its contact forces lam_n n + lam_t t (t = (n_y, -n_x))
    and their moment (c - p) x f about the reference point p, with c and n from the polygons at the tilted pose."""
    pr, cmd = tilted
    contacts = _contacts(pr, pr.start)
    p = np.array([pr.start.x, pr.start.y])
    for sd, s in zip(cmd.to_dict()["predicted"]["solutions"], cmd.predicted.solutions, strict=True):
        f, tau = np.zeros(2), 0.0
        for (c, n), ln, lt in zip(contacts, s.lam_n, s.lam_t, strict=True):
            fk = float(ln) * n + float(lt) * np.array([n[1], -n[0]])
            r = c - p
            f, tau = f + fk, tau + float(r[0] * fk[1] - r[1] * fk[0])
        w = sd["wrench_world"]
        assert set(w) == {"f_x", "f_y", "tau"}
        assert [w["f_x"], w["f_y"], w["tau"]] == pytest.approx([f[0], f[1], tau], rel=1e-9, abs=1e-12)


def test_wrench_on_twist_is_the_power_of_the_generalized_force(tilted: tuple[Problem, Any]) -> None:
    """The world wrench on the world twist, f . w, equals reaction . v_o in generalized coordinates: the same power."""
    _, cmd = tilted
    for sd, s in zip(cmd.to_dict()["predicted"]["solutions"], cmd.predicted.solutions, strict=True):
        w, t = sd["wrench_world"], sd["twist_world"]
        power = w["f_x"] * t["v_x"] + w["f_y"] * t["v_y"] + w["tau"] * t["omega_rad_s"]
        assert power == pytest.approx(float(np.asarray(s.reaction) @ np.asarray(s.v_o)), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("phi", [-2.5, 0.7, 3.0])
def test_a_placed_command_twists_follow_the_pose_it_was_placed_at(phi: float) -> None:
    """A command placed at another tilted pose (Command.at) reports the rigid-motion twists of that pose: the world
    twist does not depend on phi, the object twist is resolved along the body's axes there."""
    pr = load_problem(ROOT / "problems" / "corner-on-table-tilted.toml")
    pose = Pose(-1.0, 2.0, phi)
    cmd = closed_form_command(pr).at(0.75, pose)
    d = cmd.to_dict()
    world, obj = _rigid_twists(pose, np.asarray(cmd.v_c), 0.75)
    _assert_twist(d["twist_world"], world)
    _assert_twist(d["twist_object"], obj)
    assert cmd.predicted is not None
    for sd, s in zip(d["predicted"]["solutions"], cmd.predicted.solutions, strict=True):
        sw, so = _rigid_twists(pose, np.asarray(s.v_o), 0.75)
        _assert_twist(sd["twist_world"], sw)
        _assert_twist(sd["twist_object"], so)
        g = np.asarray(s.reaction)
        assert [sd["wrench_world"][k] for k in ("f_x", "f_y", "tau")] == pytest.approx([g[0], g[1], 0.75 * g[2]])
