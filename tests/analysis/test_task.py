"""Tasks: the chamfered peg-in-hole runs end to end, step contacts are the declared ones, bad files are explained."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from synth import ContactSpec, ProblemFileError
from synth.analysis.task import run_task
from synth.io.task_file import load_task, make_task

from ..bad_cases import BAD_FILES

ROOT = Path(__file__).resolve().parents[2]
PEG = ROOT / "tasks" / "peg-in-hole-chamfer.toml"
BAD = ROOT / "tests" / "bad_tasks"


@pytest.fixture(scope="module")
def peg():
    return load_task(PEG)


@pytest.fixture(scope="module", params=["closed-form", "qp"])
def peg_run(request, peg):
    return run_task(peg, request.param)


def test_peg_task_loads(peg):
    assert peg.name == "peg-in-hole-chamfer"
    assert [s.name for s in peg.steps] == ["approach", "chamfer", "wall", "tilt", "insert"]
    assert [s.until for s in peg.steps] == ["contact", "lost", "contact", "contact", "contact"]
    assert [len(s.contacts) for s in peg.steps] == [0, 1, 0, 1, 2]
    assert peg.steps[4].contacts[1] == ContactSpec("A", 1, 0, 4, 0.3)
    assert peg.steps[4].command.push == 0.25 and peg.steps[1].command.push == 0.5   # step override, default


def test_peg_task_runs_end_to_end(peg, peg_run):
    """Every step succeeds by its own event, each starting where the previous ended."""
    assert peg_run.success, peg_run.reason
    assert [s.reason for s in peg_run.steps] == ["contact", "lost-contact", "contact", "contact", "contact"]
    for a, b in zip(peg_run.steps, peg_run.steps[1:], strict=False):
        assert b.start == a.final_pose
    assert peg_run.steps[0].start == peg.start
    # the run ends on the bottom: the lower-right corner (mobile vertex 1) on fixed edge 5
    last = peg_run.steps[-1].simulation
    assert "B v1|f0.e5" in last.message


def test_each_step_has_its_declared_contacts(peg, peg_run):
    """At each step's start the detected contacts are exactly the declared ones, and a contact
    step keeps its contacts at every control step."""
    for st, spec in zip(peg_run.steps, peg.steps, strict=True):
        declared = tuple(c.label() for c in spec.contacts)
        assert set(st.detected) == set(declared), st.name
        for s in st.simulation.steps:
            assert set(declared) <= set(s.contacts), (st.name, s.contacts)
            if spec.free:
                assert s.contacts == () or s is st.simulation.steps[-1]


def test_penetration_below_tolerance(peg, peg_run):
    assert peg_run.max_penetration <= 1e-6 * peg.size
    traj = peg_run.trajectory()
    assert all(s.penetration <= 1e-6 * peg.size for s in traj.steps)
    assert len(traj.steps) == peg_run.control_steps
    assert all(b.t >= a.t for a, b in zip(traj.steps, traj.steps[1:], strict=False))


def test_wrong_contacts_at_a_step_start_fail_that_step(peg):
    """Declaring the wall where the chamfer is: step 1 fails before moving, naming both sets."""
    steps = list(peg.steps)
    steps[1] = replace(steps[1], contacts=(ContactSpec("B", 0, 0, 6, 0.3),))
    res = run_task(replace(peg, steps=tuple(steps)), "closed-form")
    assert not res.success and res.failed_step.index == 1
    assert res.failed_step.reason == "wrong-contacts"
    assert "detected [B v0|f0.e7], declared [B v0|f0.e6]" in res.failed_step.message
    assert res.reason == "chamfer: wrong-contacts"




@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_task_files_give_specific_errors(name):
    field, reason = BAD_FILES[name]
    path = str(BAD / name)
    with pytest.raises(ProblemFileError) as info:
        load_task(path)
    err = info.value
    assert (err.path, err.field) == (path, field)
    assert reason in err.reason
    sep = " " if err.reason.startswith("= ") else ": "  # "field = value must ...", else "field: reason"
    assert str(err).startswith(f"{path}: {field}{sep}")


def test_every_bad_task_file_is_listed():
    assert sorted(p.name for p in BAD.glob("*.toml")) == sorted(BAD_FILES)


def test_problem_level_errors_keep_their_fields():
    with open(PEG, "rb") as fh:
        data = tomllib.load(fh)
    data["mu"] = -1.0
    with pytest.raises(ProblemFileError) as info:
        make_task(data, "t.toml")
    assert (info.value.field, info.value.reason) == ("mu", "= -1.0 must be >= 0")
    with pytest.raises(ProblemFileError) as info:
        load_task(ROOT / "no-such-task.toml")
    assert info.value.reason == "file not found"


@pytest.mark.slow
def test_task_cli(tmp_path):
    out = subprocess.run([sys.executable, "-m", "synth", "task", str(PEG), "--method", "closed-form", "--json",
                          "--out", str(tmp_path)], capture_output=True, text=True, check=True).stdout
    doc = json.loads(out)
    assert doc["success"] and [s["reason"] for s in doc["steps"]][-1] == "contact"
    files = doc["files"]
    assert Path(files["picture"]).exists() and Path(files["trajectory"]).exists() and Path(files["time_plots"]).exists()
    assert all(s["stop"] for s in doc["steps"])
    bad = subprocess.run([sys.executable, "-m", "synth", "task", str(BAD / "no-steps.toml")], capture_output=True,
                         text=True)
    assert bad.returncode == 1 and "steps: is missing (required)" in bad.stderr


TASK_FILES = sorted((ROOT / "tasks").glob("*.toml"))


@pytest.mark.slow
@pytest.mark.parametrize("path", TASK_FILES, ids=[p.stem for p in TASK_FILES])
def test_every_task_file_succeeds_at_its_nominal_plant(path):
    """Every file of tasks/ loads, and both the closed form and the robust QP complete every step at the nominal
    plant (the hard part of the new tasks is their uncertainty, not their geometry)."""
    task = load_task(path)
    for method in ("closed-form", "qp"):
        res = run_task(task, method)
        assert res.success, (method, res.reason, res.failed_step.message if res.failed_step else "")
