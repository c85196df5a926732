"""Graceful degradation: where the whole uncertainty set cannot be met, the robust command covers the largest
fraction that can, down to the nominal QP, instead of refusing."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from synth import load_problem, predict, simulate
from synth.commands.degrade import SCALE_RESOLUTION, degraded_command
from synth.commands.qp.tracking import synthesize_from_state
from synth.errors import InfeasibleError
from synth.geometry.state import contact_state
from synth.model.problem import Uncertainty

ROOT = Path(__file__).resolve().parents[2]
TWO = ROOT / "problems" / "peg-in-hole-two-contacts.toml"
CHAMFER = ROOT / "problems" / "peg-at-chamfer.toml"
HUGE_TWO = Uncertainty((0.05, 1.5), 0.2, 0.05)


def _args(pr):
    c = pr.command
    return {"speed": c.speed, "push": c.push, "beta": c.beta}


@pytest.mark.parametrize(("path", "u"), [(TWO, HUGE_TWO), (CHAMFER, Uncertainty(None, 1.5, 0.0))])
def test_a_set_too_large_is_covered_as_far_as_it_can_be(path, u):
    """The robust QP refuses the whole set; the degraded command covers a fraction s in (0, 1): the robust QP over
    s times the set succeeds, over s + 2 resolutions it does not, and the command's nominal outcome is unique and in
    the desired modes."""
    pr = load_problem(path)
    st = contact_state(pr)
    with pytest.raises(InfeasibleError):
        synthesize_from_state(st, pr.p2, uncertainty=u, **_args(pr))
    cmd = degraded_command(st, pr.p2, uncertainty=u, **_args(pr))
    s = cmd.details["set_scale"]
    assert 0.0 < s < 1.0 and "covers" in cmd.details["degraded"]
    mu0 = float(st.contacts[0].mu)
    again = synthesize_from_state(st, pr.p2, uncertainty=u.scaled(s, mu0), **_args(pr))
    assert np.allclose(again.v_c, cmd.v_c, atol=1e-12)
    with pytest.raises(InfeasibleError):
        synthesize_from_state(st, pr.p2, uncertainty=u.scaled(min(1.0, s + 2 * SCALE_RESOLUTION), mu0), **_args(pr))
    pred = predict(st, cmd.v_c)
    assert pred.status == "unique" and pred.solutions[0].modes == cmd.desired_modes


def test_a_set_that_no_fraction_meets_falls_back_to_the_nominal_qp():
    """Contact points uncertain by 100 (the peg is 2.2 across): not even 1/32 of the set can be met, so the command
    is the nominal QP (set_scale 0), not a refusal."""
    pr = load_problem(CHAMFER)
    st = contact_state(pr)
    cmd = degraded_command(st, pr.p2, uncertainty=Uncertainty(None, 0.0, 100.0), **_args(pr))
    nominal = synthesize_from_state(st, pr.p2, **_args(pr))
    assert cmd.details["set_scale"] == 0.0 and np.allclose(cmd.v_c, nominal.v_c, atol=1e-12)


def test_the_whole_set_when_it_can_be_met():
    """With the problem's own set (which can be met), the degraded command is the robust QP over all of it."""
    pr = load_problem(CHAMFER)
    st = contact_state(pr)
    cmd = degraded_command(st, pr.p2, uncertainty=pr.uncertainty, **_args(pr))
    full = synthesize_from_state(st, pr.p2, uncertainty=pr.uncertainty, **_args(pr))
    assert cmd.details["set_scale"] == 1.0 and np.allclose(cmd.v_c, full.v_c, atol=1e-12)
    assert "degraded" not in cmd.details


@pytest.mark.slow
def test_a_robust_run_degrades_rather_than_refusing_on_a_plant_outside_its_set():
    """Two contacts, a set the robust QP cannot meet at the start: the closed loop used to stop 'ill-posed' at step
    0; it now reaches the goal, every step recording the fraction of the set it covered."""
    pr = replace(load_problem(TWO), uncertainty=HUGE_TWO)
    res = simulate(pr, "qp", uncertainty=HUGE_TWO)
    assert res.reached_goal, res.message
    s = res.to_dict()
    assert s["robust_steps"] == len(res.steps) and s["steps_below_full_set"] > 0
    assert 0.0 < s["min_set_scale"] < 1.0
    assert all(st.set_scale is not None and 0.0 <= st.set_scale <= 1.0 for st in res.steps)
    plain = simulate(pr, "qp", nominal=True)  # the plain (nominal) QP on the same plant reaches the goal too
    assert plain.reached_goal and all(st.set_scale is None for st in plain.steps)
