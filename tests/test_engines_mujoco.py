"""synth on MuJoCo (synth.engines.mujoco, crosscheck, runs, the sweep's --plant): the model against first
principles (mass matrix, the damping law, Coulomb sliding and sticking), then against synth's predictions."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is an optional extra: pip install 'synth[mujoco]'")

import synth  # noqa: E402
from synth import Pose, load_problem, make_problem  # noqa: E402
from synth.engines.crosscheck import crosscheck, open_loop  # noqa: E402
from synth.engines.mujoco import MujocoPlant  # noqa: E402
from synth.engines.runs import run_problem  # noqa: E402
from synth.engines.world import world_of  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


def box_data(mu: float = 0.3, damping: object = 1.0) -> dict:
    """The box on the table, without a goal that matters (open-loop tests set the command directly)."""
    with open(PROBLEMS / "box-on-table.toml", "rb") as fh:
        data = tomllib.load(fh)
    data["mu"] = mu
    data["damping"] = damping
    return data


def test_mass_matrix_is_m_times_identity_in_generalized_coordinates() -> None:
    """The joint-space mass matrix is diag(m, m, m rho^2), i.e. m I in (x, y, q = rho phi)."""
    p = load_problem(PROBLEMS / "pentagon-on-incline.toml")
    plant = MujocoPlant(world_of(p))
    M = np.zeros((3, 3))
    try:
        mujoco.mj_fullM(plant.model, plant.data, M)          # MuJoCo 4
    except TypeError:
        mujoco.mj_fullM(plant.model, M, plant.data.qM)       # MuJoCo 3
    m = plant.world.settings.mass
    S_inv = np.diag([1.0, 1.0, 1.0 / p.rho])
    assert np.allclose(S_inv @ M @ S_inv, m * np.eye(3), rtol=1e-12)


def test_actuator_forces_are_the_damping_law() -> None:
    """With the body moving at v and the command v_c, the actuators apply S B (v_c - v) to the joints (a full B)."""
    p = load_problem(PROBLEMS / "box-tipping-over-table-edge.toml")
    plant = MujocoPlant(world_of(p))
    rng = np.random.default_rng(1)
    for _ in range(5):
        v_c, v = rng.normal(size=3), rng.normal(size=3)
        plant.reset(p.start)
        plant.data.qvel[:] = plant.world.joint_velocity(v)
        plant.set_command(v_c)
        mujoco.mj_forward(plant.model, plant.data)
        f = p.damping @ (v_c - v)
        assert np.allclose(plant.data.qfrc_actuator, [f[0], f[1], p.rho * f[2]], rtol=1e-10, atol=1e-12)


def test_free_motion_settles_at_the_commanded_velocity() -> None:
    """Away from every contact the damped body reaches v = v_c (no reaction), with an anisotropic B."""
    data = box_data(damping=[[2.0, 0.3, 0.1], [0.3, 1.5, -0.2], [0.1, -0.2, 0.8]])
    data["start"]["y"] = 2.0
    del data["contacts"]
    p = make_problem(data)
    plant = MujocoPlant(world_of(p))
    v_c = np.array([0.3, 0.2, -0.4])
    plant.reset(p.start)
    plant.set_command(v_c)
    tau = plant.world.settings.mass / float(np.linalg.eigvalsh(p.damping)[0])
    plant.step(int(30 * tau / plant.timestep))
    assert np.allclose(plant.velocity(), v_c, rtol=1e-6, atol=1e-9)
    assert plant.contact_count() == 0


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.8])
def test_a_pushed_box_slides_at_the_coulomb_velocity(mu: float) -> None:
    """v_c = (u, -w, 0) on a box flat on the table, B = b I: the normal force is b w, friction mu b w, so the box
    slides at u - mu w (u > mu w), flat and in contact."""
    p = make_problem(box_data(mu=mu))
    plant = MujocoPlant(world_of(p))
    u, w = 1.0, 0.5
    plant.reset(p.start)
    plant.set_command(np.array([u, -w, 0.0]))
    T = plant.world.settings.time_scale
    plant.step(int(0.01 * T / plant.timestep))        # settle
    x0, t0 = plant.pose().x, plant.time
    plant.step(int(0.04 * T / plant.timestep))
    vx = (plant.pose().x - x0) / (plant.time - t0)
    assert vx == pytest.approx(u - mu * w, rel=2e-3)
    assert abs(plant.pose().phi) < 1e-4 and abs(plant.pose().y - 0.25) < 1e-4


def test_a_box_pushed_inside_its_friction_cone_sticks() -> None:
    """v_c = (u, -w, 0) with u < mu w: friction holds the box (creep below 0.1 % of the command)."""
    p = make_problem(box_data(mu=0.5))
    plant = MujocoPlant(world_of(p))
    plant.reset(p.start)
    v_c = np.array([0.2, -1.0, 0.0])
    plant.set_command(v_c)
    T = plant.world.settings.time_scale
    plant.step(int(0.01 * T / plant.timestep))
    x0, t0 = plant.pose().x, plant.time
    plant.step(int(0.04 * T / plant.timestep))
    assert abs((plant.pose().x - x0) / (plant.time - t0)) < 1e-3 * float(np.linalg.norm(v_c))


def test_pair_friction_in_the_compiled_model() -> None:
    """The compiled model's contact pairs carry the World's friction per (mobile piece, fixed piece)."""
    p = load_problem(PROBLEMS / "peg-in-hole-two-contacts.toml")
    plant = MujocoPlant(world_of(p))
    mus = sorted(float(x) for x in plant.model.pair_friction[:, 0])
    assert mus == sorted(plant.world.friction.values()) == [0.2, 0.2, 0.35]
    assert np.all(plant.model.pair_margin == 0.0)


@pytest.mark.parametrize("name", ["box-on-table", "box-tipping-over-table-edge", "corner-on-table-tilted",
                                  "peg-at-chamfer", "peg-in-hole-two-contacts", "square-between-two-corners",
                                  "pentagon-on-incline"])
@pytest.mark.parametrize("method", ["closed-form", "qp"])
def test_open_loop_agrees_with_synths_prediction(name: str, method: str) -> None:
    """Over the first 5 % of the motion the engine's mean velocity is within 0.5 deg and 2 % of synth's prediction
    at the mid-window pose, in the predicted modes (sliding, sticking, two contacts, a full B, non-convex holes)."""
    r = crosscheck(load_problem(PROBLEMS / f"{name}.toml"), method)
    o = r.open_loop
    assert o.status == "unique"
    assert o.modes_engine == o.modes_predicted
    assert o.angle_deg is not None and o.angle_deg <= 0.5
    assert o.speed_ratio is not None and abs(o.speed_ratio - 1) <= 0.02
    assert o.agree and r.agree


def test_an_ambiguous_prediction_reports_the_branch_the_engine_took() -> None:
    """The wedging peg's closed-form command may jam or slide in the rigid model; the engine slides: branch 2."""
    r = crosscheck(load_problem(PROBLEMS / "peg-in-hole-wedging-mu1.toml"), "closed-form")
    o = r.open_loop
    assert o.status == "ambiguous" and len(o.branches) == 2
    assert o.branches[o.branch - 1] == ["slide+", "slide-"] and ["stick", "stick"] in o.branches
    assert o.agree and "the engine took branch 2 (slide+, slide-) of 2" in o.note


def test_a_command_that_differs_from_the_prediction_is_reported() -> None:
    """The check can fail: compared with the prediction for another command, the engine's motion disagrees."""
    p = load_problem(PROBLEMS / "box-on-table.toml")
    plant = MujocoPlant(world_of(p))
    o = open_loop(plant, p, np.array([1.0, -0.5, 0.0]))          # the box slides at 0.85
    assert o.agree and o.speed_ratio == pytest.approx(1.0, abs=2e-3)
    o2 = open_loop(plant, p.with_contacts(p.contacts[:1]), np.array([1.0, -0.5, 0.0]))  # one corner only: it tips
    assert not o2.agree


@pytest.mark.slow
def test_closed_loop_reaches_the_goal_in_contact() -> None:
    """The peg slides down the hole to its goal in MuJoCo with synth re-planning, keeping both contacts, barely
    penetrating."""
    p = load_problem(PROBLEMS / "peg-in-hole-two-contacts.toml")
    r = crosscheck(p, "qp", "closed")
    c = r.closed_loop
    assert c is not None and c.reached_goal and r.synth_reached_goal
    assert c.final_error <= 1e-3 * p.size and not c.lost_contacts
    assert c.max_penetration < 1e-4 * p.size


@pytest.mark.slow
def test_a_robust_engine_run_degrades_rather_than_refusing() -> None:
    """Two contacts and a set the robust QP cannot meet (the rigid twin is in tests/commands/test_degrade.py): the
    engine's closed loop used to stop 'ill-posed' at control step 0; it now runs through synth.Controller, covers
    the largest fraction of the set it can, and reaches the goal in MuJoCo."""
    from dataclasses import replace

    from synth.model.problem import Uncertainty

    p = load_problem(PROBLEMS / "peg-in-hole-two-contacts.toml")
    huge = Uncertainty((0.05, 1.5), 0.2, 0.05)
    with pytest.raises(synth.SynthError):
        synth.synthesize(replace(p, uncertainty=huge))
    r = run_problem(MujocoPlant(world_of(p)), p, "qp", uncertainty=huge)
    assert r.reason == "goal", r.message


def test_pulling_away_loses_the_contact() -> None:
    """A constant command off the table: the run stops with lost-contact, naming both corners."""
    p = load_problem(PROBLEMS / "box-on-table.toml")
    plant = MujocoPlant(world_of(p))
    r = run_problem(plant, p, "constant", v_c=np.array([0.5, 0.5, 0.0]))
    assert r.reason == "lost-contact" and set(r.lost_contacts) == {"B0/0.2", "B1/0.2"}


@pytest.mark.slow
@pytest.mark.parametrize("method", ["closed-form", "qp"])
def test_the_chamfer_task_runs_end_to_end_in_mujoco(method: str) -> None:
    """The five steps of the chamfered peg-in-hole task succeed in MuJoCo as in synth's simulator, each ending
    where synth's does to within 1 % of the size."""
    from synth.analysis.task import run_task as rigid_run_task
    from synth.engines.runs import make_plant, run_task, task_world
    from synth.io.task_file import load_task

    t = load_task(ROOT / "tasks" / "peg-in-hole-chamfer.toml")
    r = run_task(make_plant("mujoco", task_world(t)), t, method, uncertainty=t.uncertainty if method == "qp" else None)
    rigid = rigid_run_task(t, method)
    assert r.success and rigid.success, r.reason
    for a, b in zip(r.steps, rigid.steps, strict=True):
        assert a.run is not None
        pa, pb = a.run.final_pose, b.final_pose
        assert math.dist((pa.x, pa.y, t.base.rho * pa.phi), (pb.x, pb.y, t.base.rho * pb.phi)) < 0.01 * t.size


@pytest.mark.slow
def test_crosscheck_cli_prints_the_json_fields() -> None:
    """`synth crosscheck --json --closed-loop` gives the issue's fields per run and exits 0 when all agree."""
    out = subprocess.run([sys.executable, "-m", "synth", "crosscheck", str(PROBLEMS / "peg-at-chamfer.toml"),
                          "--engine", "mujoco", "--closed-loop", "--json"], capture_output=True, text=True, cwd=ROOT,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    runs = json.loads(out.stdout)
    assert [r["method"] for r in runs] == ["closed-form", "qp"]
    for r in runs:
        assert r["engine"] == "mujoco" and r["engine_version"] == mujoco.__version__
        for k in ("angle_deg", "speed_ratio", "modes_engine", "modes_predicted", "agree"):
            assert k in r["open_loop"]
        for k in ("reached_goal", "final_error", "max_penetration", "lost_contacts"):
            assert k in r["closed_loop"]


@pytest.mark.slow
def test_the_sweep_runs_the_same_plants_in_mujoco() -> None:
    """--plant mujoco: every sample has rigid and MuJoCo rows with the same drawn plant, and the rigid rows are
    those of a rigid-only sweep with the same seed."""
    from synth.analysis.sweep import sweep
    from synth.engines.sweep import engine_plant

    p = load_problem(PROBLEMS / "peg-at-chamfer.toml")
    both = sweep(p, 3, seed=4, workers=1, scales=(1.0,), plant=engine_plant("mujoco"))
    rigid = sweep(p, 3, seed=4, workers=1, scales=(1.0,))
    assert both.methods == ("closed-form", "qp", "closed-form@mujoco", "qp@mujoco")
    assert [r for r in both.rows if "plant" not in r] == rigid.rows
    keys = ("mu", "fixed0_theta", "grasp_shift", "start_x", "start_phi")
    for i in range(3):
        rows = [r for r in both.rows if r["sample"] == i]
        assert len(rows) == 4 and len({tuple(r[k] for k in keys) for r in rows}) == 1
    s = both.summary()
    assert set(s["methods"]) == set(both.methods)


def test_crosscheck_runs_the_requested_command() -> None:
    """The open-loop command is synth's own: the closed form at the start, as synth.closed_form_command gives it."""
    p = load_problem(PROBLEMS / "plank-on-fulcrum.toml")
    r = crosscheck(p, "closed-form")
    assert np.allclose(r.open_loop.v_c, synth.closed_form_command(p).v_c, rtol=1e-12)
    assert r.engine == "mujoco" and r.engine_version == mujoco.__version__
    assert r.to_dict()["closed_loop"] is None


def test_the_pose_round_trips_through_the_engine() -> None:
    """Resetting puts the body at the pose (qpos = x, y, phi), at rest."""
    p = load_problem(PROBLEMS / "square-between-two-corners.toml")
    plant = MujocoPlant(world_of(p))
    pose = Pose(0.1, -0.2, 0.3)
    plant.reset(pose)
    assert plant.pose() == pose and np.all(plant.velocity() == 0.0)


def test_the_report_helpers_give_a_cell_and_a_picture() -> None:
    """engine_comparison (picklable for the report's workers), agrees_cell and draw_paths for one problem."""
    import pickle

    from synth.engines.report import agrees_cell, draw_paths, engine_comparison

    p = load_problem(PROBLEMS / "peg-at-chamfer.toml")
    comp = pickle.loads(pickle.dumps(engine_comparison(p)))
    for m in ("closed-form", "qp"):
        text, ok, tip = agrees_cell(comp, m)
        assert ok is True and text.startswith("\u2713") and "closed loop goal" in tip
        assert comp.paths[m][0][1:] == (p.start.x, p.start.y, p.start.phi)
    fig = draw_paths(p, comp, {m: synth.simulate(p, m) for m in ("closed-form", "qp")})
    assert len(fig.axes[0].lines) == 4


@pytest.mark.slow
def test_the_comparison_report_has_an_engine_column_and_the_paths_picture(tmp_path: Path) -> None:
    """`synth compare --engine mujoco`: a 'MuJoCo agrees' group in the summary with a check mark for each command
    whose unique prediction the engine confirmed and a branch for the ambiguous one, a paths picture per problem with
    a legend, axis units and a caption, and report.json valid against its schema with the engine's cells."""
    import matplotlib

    matplotlib.use("Agg")
    from synth.cli import main
    from tests.schema_check import validate

    files = [str(PROBLEMS / "peg-in-hole-two-contacts.toml"), str(PROBLEMS / "peg-in-hole-wedging-mu1.toml")]
    assert main(["compare", *files, "--out", str(tmp_path / "r"), "--quiet", "--jobs", "1", "--engine", "mujoco"]) == 0
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    validate("report", doc)
    two, wedge = doc["problems"]
    assert two["engine"]["engine"] == "mujoco" and two["engine"]["engine_version"] == mujoco.__version__
    assert all(c["ok"] is True and c["text"].startswith("\u2713") for c in two["engine"]["cells"].values())
    assert "branch" in wedge["engine"]["cells"]["closed-form"]["text"]  # synth: ambiguous; the engine took one
    assert "engine-paths" in two["images"] and (tmp_path / "r" / two["images"]["engine-paths"]).is_file()
    html = (tmp_path / "r" / "index.html").read_text()
    assert "MuJoCo agrees" in html and "On mujoco" in html

    from synth.engines.report import draw_paths, engine_comparison
    from synth.report.plot import caption_of

    p = load_problem(files[0])
    fig = draw_paths(p, engine_comparison(p), {m: synth.simulate(p, m) for m in ("closed-form", "qp")})
    ax = fig.axes[0]
    assert ax.get_legend() is not None and "[" in ax.get_xlabel() and "[" in ax.get_ylabel() and caption_of(fig)


@pytest.mark.slow
def test_the_comparison_report_without_an_engine_has_no_engine_column(tmp_path: Path) -> None:
    """`--engine none`: the report is the rigid one, with no engine cells or pictures."""
    from synth.cli import main

    f = str(PROBLEMS / "plank-on-fulcrum.toml")
    assert main(["compare", f, "--out", str(tmp_path / "r"), "--quiet", "--jobs", "1", "--engine", "none"]) == 0
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    assert doc["problems"][0]["engine"] is None and "engine-paths" not in doc["problems"][0]["images"]
    assert "agrees" not in (tmp_path / "r" / "index.html").read_text()
