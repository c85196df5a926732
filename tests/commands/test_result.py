"""The command result as a user reads it (synth.commands.result): its JSON form, its twists in both frames, its text
summary and repr, each checked against the command's own vectors and a hand-computed rigid-body twist."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from synth import closed_form_command, load_problem
from synth.commands.result import Command, SolverInfo
from synth.errors import InputError
from synth.model.problem import Pose

ROOT = Path(__file__).resolve().parents[2]


def _hand_twist(v, rho, phi, frame):
    """(v_x, v_y, omega) with omega = v_q / rho; the object frame's (v_x, v_y) rotated by -phi."""
    vx, vy = float(v[0]), float(v[1])
    if frame == "object":
        c, s = math.cos(phi), math.sin(phi)
        vx, vy = c * vx + s * vy, -s * vx + c * vy
    return {"v_x": vx, "v_y": vy, "omega_rad_s": float(v[2]) / rho}


@pytest.fixture(scope="module")
def command():
    pr = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    return pr, closed_form_command(pr)


def test_the_json_form_holds_the_vectors_twists_modes_prediction_and_tie(command):
    """to_dict: v_c, v_t, v_f as lists of floats, both twists as hand-computed, the desired modes, the prediction
    with each solution's twists and wrench, no solver for the closed form, and the tie flags; it is valid JSON."""
    pr, c = command
    d = c.to_dict()
    assert d["method"] == "closed-form"
    for key in ("v_c", "v_t", "v_f"):
        assert d[key] == [float(x) for x in getattr(c, key)] and all(type(x) is float for x in d[key])
    for frame in ("world", "object"):
        assert d[f"twist_{frame}"] == pytest.approx(_hand_twist(c.v_c, pr.rho, pr.start.phi, frame))
    assert d["desired_modes"] == list(c.desired_modes)
    assert d["predicted"]["status"] == c.predicted.status
    sols = d["predicted"]["solutions"]
    assert len(sols) == len(c.predicted.solutions) >= 1
    for sd, s in zip(sols, c.predicted.solutions, strict=True):
        assert sd["modes"] == list(s.modes)
        assert sd["twist_world"] == pytest.approx(_hand_twist(s.v_o, pr.rho, pr.start.phi, "world"))
        assert sd["twist_object"] == pytest.approx(_hand_twist(s.v_o, pr.rho, pr.start.phi, "object"))
        assert set(sd["wrench_world"]) == {"f_x", "f_y", "tau"}
    assert d["solver"] is None
    assert d["tie"] is False and d["ties"] == []
    assert json.loads(json.dumps(d)) == d


def test_a_command_from_a_bare_state_has_no_twists_and_asks_for_rho_and_phi():
    """Without rho and pose the JSON form has no twists, the prediction's solutions none either, and twist() names
    what it needs; with rho= and phi= given it computes them."""
    v = np.array([0.3, -0.4, 0.5])
    c = Command("qp", v, v * 0.5, v * 0.5, ("stick",),
                solver=SolverInfo("daqp", "optimal", 1e-16, 2e-16, 0.0, 1.5e-5, 3), details={"tie": True, "ties": [0]})
    d = c.to_dict()
    assert "twist_world" not in d and "twist_object" not in d and d["predicted"] is None
    assert d["solver"] == {"name": "daqp", "status": "optimal", "primal_residual": 1e-16, "dual_residual": 2e-16,
                           "duality_gap": 0.0, "iterations": 3, "solve_time_s": 1.5e-5}
    assert d["tie"] is True and d["ties"] == [0]
    with pytest.raises(InputError, match="rho= and phi="):
        c.twist()
    assert c.twist("object", rho=2.0, phi=0.3) == pytest.approx(list(_hand_twist(v, 2.0, 0.3, "object").values()))
    placed = c.at(2.0, Pose(1.0, 2.0, -0.7))
    assert placed.rho == 2.0 and placed.pose == Pose(1.0, 2.0, -0.7) and placed.v_c is c.v_c
    assert placed.twist() == pytest.approx(list(_hand_twist(v, 2.0, -0.7, "world").values()))
    assert placed.twist(phi=0.0) == pytest.approx([0.3, -0.4, 0.25])


def test_summary_and_repr_show_the_vectors_modes_and_outcome(command):
    """The text summary lists v_c, v_t, v_f to four digits, the twists, the desired modes and the predicted status
    with each solution's modes; the repr names the method, v_c and the outcome; the notebook form is the summary in
    <pre>."""
    pr, c = command
    text = c.summary()
    lines = text.splitlines()
    assert lines[0].startswith("closed-form command: v_c = (" + ", ".join(f"{float(x):+.4g}" for x in c.v_c) + ")")
    assert "v_t = (" + ", ".join(f"{float(x):+.4g}" for x in c.v_t) + ")" in lines[1]
    assert "v_f = (" + ", ".join(f"{float(x):+.4g}" for x in c.v_f) + ")" in lines[1]
    tw = _hand_twist(c.v_c, pr.rho, pr.start.phi, "world")
    assert "world (" + ", ".join(f"{x:+.4g}" for x in tw.values()) + ")" in lines[2]
    assert lines[3] == f"  desired modes: {', '.join(c.desired_modes)}"
    assert lines[4] == (f"  predicted: {c.predicted.status}, "
                        + "; ".join(", ".join(s.modes) for s in c.predicted.solutions))
    r = repr(c)
    assert r == (f"Command('closed-form', v_c=({', '.join(f'{float(x):.4g}' for x in c.v_c)}), desired "
                 f"{'/'.join(c.desired_modes)}, predicted {c.predicted.status})")
    assert c._repr_html_() == "<pre>" + text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;") + "</pre>"
    bare = Command("qp", np.zeros(3), np.zeros(3), np.zeros(3), ())
    assert repr(bare) == "Command('qp', v_c=(0, 0, 0), desired -)"
    assert bare.summary().splitlines()[-1] == "  desired modes: -"


@pytest.mark.parametrize("rho, pose", [(2.0, None), (None, Pose(1.0, 2.0, 0.3))])
def test_a_command_knowing_only_rho_or_only_the_pose_has_no_twists(rho, pose):
    """Twists need both rho and the pose's phi: with only one of them the JSON form, its solutions and the summary
    carry no twist or wrench, and twist() asks for what is missing."""
    pr = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    c = closed_form_command(pr)
    part = Command(c.method, c.v_c, c.v_t, c.v_f, c.desired_modes, c.predicted, rho=rho, pose=pose)
    d = part.to_dict()
    assert "twist_world" not in d and "twist_object" not in d
    assert all("twist_world" not in s and "wrench_world" not in s for s in d["predicted"]["solutions"])
    assert "twist" not in part.summary()
    with pytest.raises(InputError, match="rho= and phi="):
        part.twist()


def test_a_command_without_tie_details_reports_no_tie():
    """A command whose details say nothing of ties (a QP's) reports tie false and no tied contacts."""
    v = np.array([0.1, 0.2, 0.3])
    d = Command("qp", v, v, np.zeros(3), ("slide+",)).to_dict()
    assert d["tie"] is False and d["ties"] == []
