"""Closed-loop simulation: goals reached, contacts made and broken without penetration, stops explained."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from synth import load_problem, make_problem
from synth.analysis.simulation import penetration_depth, simulate

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))
BOX = [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _free_box(y: float, phi: float = 0.0, mu: float = 0.3, goal=(0.0, 0.25, 0.0)):
    return make_problem({"mu": mu, "mobile": {"vertices": BOX}, "fixed": [{"vertices": TABLE}],
                         "start": {"x": 0.0, "y": y, "phi": phi},
                         "goal": {"x": goal[0], "y": goal[1], "phi": goal[2]}})


#: Problems built to fail with some method, and how: the wedging peg's closed-form command can jam
#: beside sliding and the simulator follows the jam (pessimistic rule); the QP avoids the jam.
EXPECTED = {("peg-in-hole-wedging-mu1", "closed-form"): "jammed"}


@pytest.mark.slow
@pytest.mark.parametrize("method", ["closed-form", "qp"])
@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_problem_files_reach_goal_without_penetration(path, method):
    """Every problems/ file reaches its goal in closed loop (unless built to jam), with penetration below
    1e-6 of the object's size."""
    pr = load_problem(path)
    res = simulate(pr, method)
    expected = EXPECTED.get((path.stem, method), "goal")
    assert res.reason == expected, res.message
    assert res.max_penetration <= 1e-6 * pr.size
    if expected != "goal":
        return
    assert res.max_penetration <= 1e-6 * pr.size
    assert all(s.penetration <= 1e-6 * pr.size for s in res.steps)
    assert res.final_error <= 1e-3 * pr.size


def test_falling_block_lands_flat_and_jams():
    """A tilted block pushed down touches with one corner, pivots onto its face, then jams; no penetration."""
    pr = _free_box(0.6, phi=0.2)
    assert pr.contacts == ()
    res = simulate(pr, "constant", v_c=np.array([0.0, -1.0, 0.0]), max_steps=5000)
    assert res.reason == "jammed", res.message
    counts = [len(s.contacts) for s in res.steps]
    assert counts[0] == 0 and 1 in counts and counts[-1] == 2
    assert abs(res.final_pose.phi) < 1e-6 and abs(res.final_pose.y - 0.25) < 1e-6
    assert res.max_penetration <= 1e-6 * pr.size
    assert penetration_depth(pr, res.final_pose) <= 1e-6 * pr.size


def test_sliding_off_the_table_loses_the_contact():
    """Sliding a box past the end of the table stops with 'lost-contact'."""
    pr = load_problem(ROOT / "problems" / "box-on-table.toml")
    from dataclasses import replace

    from synth.model.problem import Pose

    pr = replace(pr, goal=Pose(8.0, 0.25, 0.0))
    res = simulate(pr, "qp")
    assert res.reason == "lost-contact", res.message
    assert 4.0 < res.final_pose.x < 5.6


def test_pushing_straight_down_jams_immediately():
    """A box on the table commanded straight into it does not move: 'jammed'."""
    pr = load_problem(ROOT / "problems" / "box-on-table.toml")
    res = simulate(pr, "constant", v_c=np.array([0.0, -1.0, 0.0]))
    assert res.reason == "jammed"
    assert res.steps[-1].modes == ("stick", "stick")


@pytest.mark.slow
def test_trajectory_and_picture_files(tmp_path):
    """`synth simulate --out` writes a CSV trajectory with one row per step and a PNG picture."""
    f = ROOT / "problems" / "box-on-table.toml"
    out = subprocess.run([sys.executable, "-m", "synth", "simulate", str(f), "--out", str(tmp_path), "--json"],
                         capture_output=True, text=True, check=True)
    s = json.loads(out.stdout)
    assert s["reached_goal"] and s["reason"] == "goal"
    with open(s["files"]["trajectory"], newline="") as fh:
        assert fh.readline().startswith("# synth {")  # the header line: schema, units, rho
        rows = list(csv.DictReader(fh))
    assert len(rows) == s["control_steps"]
    assert float(rows[-1]["x"]) > 0.9
    for key in ("picture", "time_plots"):
        png = Path(s["files"][key]).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert out.stdout.count("{") >= 1 and "wrote" not in out.stdout  # --json: one document, the paths in it


@pytest.mark.slow
def test_simulate_cli_exit_code_tells_goal():
    """`synth simulate` exits 0 at the goal and 3 otherwise, without a traceback."""
    f = ROOT / "problems" / "box-on-table.toml"
    ok = subprocess.run([sys.executable, "-m", "synth", "simulate", str(f), "--velocity", "0,-1,0"],
                        capture_output=True, text=True)
    assert ok.returncode == 3 and "jammed" in ok.stdout and "Traceback" not in ok.stderr
    bad = subprocess.run([sys.executable, "-m", "synth", "simulate", str(f), "--velocity", "1,x"],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "VX,VY,VQ" in bad.stderr and "Traceback" not in bad.stderr


def test_closed_form_simulation_ignores_an_uncertainty_set() -> None:
    """`simulate(..., "closed-form", uncertainty=...)` (the CLI passes the file's set) runs the plain closed form."""
    pr = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    assert pr.uncertainty is not None
    with_set = simulate(pr, "closed-form", uncertainty=pr.uncertainty)
    plain = simulate(pr, "closed-form")
    assert with_set.reason == plain.reason == "goal"
    assert [s.pose for s in with_set.steps] == [s.pose for s in plain.steps]
