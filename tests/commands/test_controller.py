"""synth.Controller: the command of a problem's contact situation at a measured pose, with its per-run state."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import synth
from synth import Controller, Pose, load_problem, predict, simulate
from synth.commands.degrade import degraded_command
from synth.geometry.contact import contact_geometry
from synth.geometry.state import ContactState, contact_state
from synth.model.problem import Uncertainty

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "problems" / "box-on-table.toml"
CHAMFER = ROOT / "problems" / "peg-at-chamfer.toml"
TWO = ROOT / "problems" / "peg-in-hole-two-contacts.toml"


def _along_the_contacts(pr: synth.Problem, n: int) -> list[Pose]:
    """Poses on the way from the start toward the goal, as the closed loop visits them."""
    res = simulate(pr, "closed-form", max_steps=n)
    return [s.pose for s in res.steps]


@pytest.mark.parametrize("path", [BOX, CHAMFER, TWO])
def test_closed_form_controller_gives_the_closed_form_at_each_pose(path: Path) -> None:
    """At each pose: the command of closed_form_command there, |v_c - v_t| = push, and a predicted motion that
    keeps every contact (zero normal speed) and heads toward the goal."""
    pr = load_problem(path)
    ctl = Controller(pr)
    for pose in _along_the_contacts(pr, 12):
        got = ctl.command(pose)
        ref = synth.closed_form_command(pr, pose=pose)
        np.testing.assert_allclose(got.v_c, ref.v_c, rtol=0, atol=1e-14 * pr.command.speed)
        assert got.desired_modes == ref.desired_modes
        assert math.isclose(float(np.linalg.norm(got.v_c - got.v_t)), pr.command.push, rel_tol=1e-12)
        assert got.predicted is not None and got.predicted.status == "unique"
        sol = got.predicted.solutions[0]
        assert np.all(np.abs(sol.normal_speed) <= 1e-9 * pr.command.speed)
        p = pose.generalized(pr.rho)
        assert float(sol.v_o @ (pr.p2 - p)) > 0.0


def test_qp_controller_gives_the_nominal_qp_at_each_pose() -> None:
    """robust=False: the KKT-checked nominal QP of synthesize(..., nominal=True) at the pose, with its solver info."""
    pr = load_problem(CHAMFER)
    ctl = Controller(pr, "qp", robust=False)
    assert not ctl.robust
    for pose in _along_the_contacts(pr, 6):
        got = ctl.command(pose)
        ref = synth.synthesize(pr, pose=pose, nominal=True)
        np.testing.assert_allclose(got.v_c, ref.v_c, rtol=1e-9, atol=1e-12)
        assert got.solver is not None and got.solver.status == "optimal"
        assert got.predicted is not None and got.predicted.status == "unique"


@pytest.mark.slow
def test_robust_controller_is_the_degraded_command_with_the_previous_fraction_as_hint() -> None:
    """robust=None with [uncertainty]: each call is degraded_command at the pose's state with the previous call's
    set_scale as hint (a set too large to be met is covered in part, call after call)."""
    pr = load_problem(TWO)
    huge = Uncertainty((0.05, 1.5), 0.2, 0.05)
    ctl = Controller(pr, "qp", uncertainty=huge)
    assert ctl.robust and ctl.uncertainty is huge
    c = pr.command
    hint = None
    poses = _along_the_contacts(pr, 3)
    for pose in poses:
        got = ctl.command(pose, predict=False)
        st = contact_state(pr, pose)
        ref = degraded_command(st, pr.p2, speed=c.speed, push=c.push, beta=c.beta, uncertainty=huge, predict=False,
                               tol=pr.tol, hint=hint)
        hint = ref.details["set_scale"]
        assert got.details["set_scale"] == hint and 0.0 < hint < 1.0
        np.testing.assert_allclose(got.v_c, ref.v_c, rtol=1e-9, atol=1e-12)
        assert got.predicted is None
    assert ctl.last_scale == hint
    ctl.reset()
    assert ctl.last_scale is None


def test_robust_default_follows_the_problem() -> None:
    """robust=None: robust exactly when the problem has [uncertainty]; the closed form is never robust."""
    assert Controller(load_problem(CHAMFER), "qp").robust
    assert not Controller(load_problem(BOX), "qp").robust
    assert not Controller(load_problem(CHAMFER)).robust
    assert Controller(load_problem(CHAMFER), "qp").uncertainty == load_problem(CHAMFER).uncertainty


def test_command_many_is_command_at_each_pose() -> None:
    """command_many of an (n, 3) array or of Pose objects gives command at each pose, in order."""
    pr = load_problem(BOX)
    poses = _along_the_contacts(pr, 5)
    arr = np.array([[p.x, p.y, p.phi] for p in poses])
    ctl = Controller(pr)
    many = ctl.command_many(arr)
    assert len(many) == len(poses)
    for c, p in zip(many, ctl.command_many(poses), strict=True):
        np.testing.assert_array_equal(c.v_c, p.v_c)
    for c, pose in zip(many, poses, strict=True):
        np.testing.assert_array_equal(c.v_c, ctl.command(pose).v_c)


def test_controller_state_is_the_contact_state_at_the_pose() -> None:
    """Controller.state(pose): the problem's contacts' geometry at the pose (n', v_f, gaps), B^-1 computed once."""
    pr = load_problem(TWO)
    ctl = Controller(pr)
    pose = Pose(pr.start.x + 0.01, pr.start.y - 0.02, pr.start.phi + 0.01)
    st = ctl.state(pose)
    assert isinstance(st, ContactState) and st.pose == pose
    for g, spec in zip(st.contacts, pr.contacts, strict=True):
        ref = contact_geometry(pr, spec, pose)
        np.testing.assert_array_equal(g.n_prime, ref.n_prime)
        np.testing.assert_array_equal(g.v_f, ref.v_f)
        assert g.gap == ref.gap
    np.testing.assert_allclose(st.W @ pr.damping, np.eye(3), atol=1e-12)
    assert st.W is ctl.W


def test_predict_false_leaves_the_forward_check_out() -> None:
    """predict=False: no prediction attached; predicting the command afterwards gives the attached one."""
    pr = load_problem(CHAMFER)
    ctl = Controller(pr)
    a, b = ctl.command(pr.start, predict=False), ctl.command(pr.start)
    assert a.predicted is None and b.predicted is not None
    again = predict(ctl.state(pr.start), a.v_c)
    np.testing.assert_array_equal(again.solutions[0].v_o, b.predicted.solutions[0].v_o)


def test_hold_policy_holds_the_robust_correction_between_syntheses() -> None:
    """resynthesize=4: a robust QP at the first call and every 4th; in between v_c = v_t(pose) + the held v_f,
    whose nominal outcome is unique in the desired modes (else it re-synthesizes)."""
    pr = load_problem(CHAMFER)
    ctl = Controller(pr, "qp", resynthesize=4)
    every = Controller(pr, "qp")
    poses = _along_the_contacts(pr, 9)
    held = []
    v_f0 = None
    for i, pose in enumerate(poses):
        c = ctl.command(pose)
        held.append(c.details.get("held", 0))
        if held[-1] == 0:
            v_f0 = c.v_f
            np.testing.assert_allclose(c.v_c, every.command(pose).v_c, rtol=1e-9, atol=1e-12)
        else:
            assert v_f0 is not None
            np.testing.assert_array_equal(c.v_f, v_f0)
            np.testing.assert_allclose(c.v_c, c.v_t + v_f0, rtol=0, atol=1e-15)
            assert c.predicted is not None and c.predicted.status == "unique"
            assert tuple(c.predicted.solutions[0].modes) == c.desired_modes
        assert "set_scale" in c.details, i
    assert held == [0, 1, 2, 3, 0, 1, 2, 3, 0][:len(poses)]


def test_simulate_with_the_hold_policy_reaches_the_goal() -> None:
    """The closed loop with the hold policy reaches the goal of the chamfer problem like the per-step QP does,
    and records the set's fraction at every step."""
    pr = load_problem(CHAMFER)
    a = simulate(pr, "qp", uncertainty=pr.uncertainty)
    b = simulate(pr, "qp", uncertainty=pr.uncertainty, resynthesize=10)
    assert a.reached_goal and b.reached_goal
    assert all(s.set_scale is not None for s in b.steps)
    assert abs(len(a.steps) - len(b.steps)) <= 0.1 * len(a.steps) + 2
