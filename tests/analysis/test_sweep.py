"""Monte Carlo sweeps: reproducible from the seed wherever they run, correct statistics, robust QP vs closed form,
physically consistent plants."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from synth import contact_geometry, detect_contacts, load_problem, make_problem
from synth.analysis.plant import Perturbation, default_start_error, draw_plant, plant_problem, start_defect
from synth.analysis.pool import Interrupted
from synth.analysis.records import SampleRecords, sweep_header
from synth.analysis.simulation import penetration_depth
from synth.analysis.sweep import SweepResult, run_sample, sample_specs, sweep, wilson_interval
from synth.errors import InputError
from synth.io.task_file import load_source, load_task
from synth.model.task import Task
from synth.report.sweep import plot_margins, plot_success, summary_text, write_sweep

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))
PEG_TASK = ROOT / "tasks" / "peg-in-hole-chamfer.toml"
N = 6


def _slow_box():
    """Slow sliding with a firm push and a wide friction interval: the closed form, built for the
    nominal mu = 0.3, sticks when the true mu is above about 0.4."""
    with open(ROOT / "problems" / "box-on-table.toml", "rb") as fh:
        data = tomllib.load(fh)
    data["command"] = {"speed": 0.1, "push": 1.0}
    data["goal"]["x"] = 0.1
    data["uncertainty"] = {"mu": [0.2, 0.6], "normal_angle": 0.01, "position": 0.005}
    return make_problem(data, path="slow-box")


@pytest.fixture(scope="module")
def box():
    return _slow_box()


@pytest.fixture(scope="module")
def ref(box):
    return sweep(box, N, seed=11, workers=1, scales=(1.0,))


def test_wilson_interval_by_hand():
    # 8 of 10, z = 1.96: centre (0.8 + z^2/20) / (1 + z^2/10), half-width z sqrt(0.016 + z^2/400) / (1 + z^2/10)
    z = 1.959963984540054
    d = 1 + z * z / 10
    c = (0.8 + z * z / 20) / d
    h = z * math.sqrt(0.8 * 0.2 / 10 + z * z / 400) / d
    lo, hi = wilson_interval(8, 10)
    assert math.isclose(lo, c - h) and math.isclose(hi, c + h)
    assert round(lo, 4) == 0.4902 and round(hi, 4) == 0.9433
    assert wilson_interval(0, 10) == (0.0, pytest.approx(z * z / (10 + z * z)))     # = 0.2775
    assert wilson_interval(10, 10) == (pytest.approx(10 / (10 + z * z)), 1.0)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_summary_rates_and_intervals(box):
    rows = []
    for i in range(10):
        rows.append({"sample": i, "scale": 1.0 if i < 5 else 2.0, "method": "closed-form", "success": int(i < 3),
                     "reason": "goal" if i < 3 else "jammed", "min_normal_force": 0.1 * i, "final_error": 0.0,
                     "control_steps": 10})
        rows.append({"sample": i, "scale": 1.0 if i < 5 else 2.0, "method": "qp", "success": int(i != 9),
                     "reason": "goal" if i != 9 else "ill-posed", "min_normal_force": 0.5, "final_error": 0.0,
                     "control_steps": 12})
    res = SweepResult(box, rows, 0, 10, (1.0, 2.0), (0.0, 0.0, 0.0), ("closed-form", "qp"))
    s = res.summary()
    cf, qp = s["methods"]["closed-form"], s["methods"]["qp"]
    assert (cf["overall"]["successes"], cf["overall"]["n"], cf["overall"]["rate"]) == (3, 10, 0.3)
    assert cf["overall"]["wilson95"] == list(wilson_interval(3, 10))
    assert cf["by_scale"]["1.0"]["successes"] == 3 and cf["by_scale"]["2.0"]["successes"] == 0
    assert qp["by_scale"]["2.0"]["rate"] == 0.8 and qp["overall"]["reasons"] == {"goal": 9, "ill-posed": 1}
    assert cf["overall"]["min_normal_force"]["min"] == 0.0 and cf["overall"]["min_normal_force"]["max"] == 0.9
    p = s["paired"]
    assert {k: p[k] for k in ("methods", "n", "both", "only closed-form", "only qp", "neither")} == {
        "methods": ["closed-form", "qp"], "n": 10, "both": 3, "only closed-form": 0, "only qp": 6, "neither": 1}
    assert p["mcnemar_p"] == pytest.approx(2 / 2**6, rel=1e-12)  # six discordant samples, all one way
    assert s["pairs"] == [p] and set(p["by_scale"]) == {"1.0", "2.0"}
    assert sum(t["only qp"] for t in p["by_scale"].values()) == 6


def test_same_seed_gives_identical_results_in_a_process_pool(box, ref, tmp_path):
    again = sweep(box, N, seed=11, workers=2, scales=(1.0,))
    assert again.rows == ref.rows
    ref.write_csv(tmp_path / "a.csv")
    again.write_csv(tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_different_seeds_differ(box, ref):
    other = sweep(box, 1, seed=12, workers=1, scales=(1.0,), methods=("closed-form",))
    assert other.rows[0]["mu"] != ref.rows[0]["mu"] and other.rows[0]["start_x"] != ref.rows[0]["start_x"]
    same = sweep(box, 1, seed=11, workers=1, scales=(1.0,), methods=("closed-form",))
    assert same.rows == ref.rows[:1]   # a prefix of the same seed


@pytest.mark.slow
def test_dask_cluster_gives_the_local_results(box, ref):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=False, threads_per_worker=1, dashboard_address=":0") as cl:
        res = sweep(box, N, seed=11, scheduler=cl.scheduler_address, scales=(1.0,))
    assert res.rows == ref.rows
    assert res.meta["executor"].startswith("dask ")


def test_robust_qp_beats_the_closed_form_that_loses_its_mode(ref):
    s = ref.summary()["methods"]
    cf, qp = s["closed-form"]["overall"], s["qp"]["overall"]
    assert qp["rate"] >= cf["rate"]
    assert cf["rate"] < 1.0 and qp["rate"] == 1.0
    # the closed form fails by sticking (it loses the sliding mode), where the true mu is high
    failed = [r for r in ref.by_method("closed-form") if not r["success"]]
    assert {r["reason"] for r in failed} == {"jammed"}
    assert min(r["mu"] for r in failed) > 0.35


def _plants(source, scale, n=4, seed=5):
    rng = np.random.default_rng(seed)
    return [draw_plant(source, rng, scale=scale) for _ in range(n)]


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_plant_start_keeps_the_listed_contacts_without_overlap(path):
    pr = load_problem(path)
    for scale in (1.0, 2.0):
        for ps in _plants(pr, scale):
            plant = ps.plant
            assert start_defect(plant, plant.contacts, plant.start) is None
            for c in plant.contacts:
                g = contact_geometry(plant, c, plant.start)
                assert abs(g.gap) <= pr.tol and g.inside_edge(pr.tol)
            assert penetration_depth(plant, plant.start) <= pr.tol
            found = {c.key() for c in detect_contacts(plant.mobile, plant.fixed, plant.start, 10 * pr.tol, plant.mu,
                                                      pr.rho)}
            assert {c.key() for c in plant.contacts} <= found
            se = default_start_error(pr.uncertainty)
            assert ps.perturbation.magnitude(pr.uncertainty, pr.mu, se) <= scale + 1e-12


def test_two_contacts_on_one_polygon_stay_consistent(box):
    """Table rotated by theta, box rotated by alpha in the gripper: the box re-seats flush, phi = theta - alpha."""
    pert = Perturbation(0.5, (0.01,), (0.004,), 0.003, -0.002, (0.004, -0.003, 0.008))
    plant = plant_problem(box, pert)
    assert start_defect(plant, plant.contacts, plant.start) is None
    assert math.isclose(plant.start.phi, 0.01 - 0.003, abs_tol=1e-12)
    g0, g1 = (contact_geometry(plant, c, plant.start) for c in plant.contacts)
    assert np.allclose(g0.n, [-math.sin(0.01), math.cos(0.01)]) and np.allclose(g0.n, g1.n)
    assert all(c.mu == 0.5 for c in plant.contacts) and plant.mu == 0.5


def test_plant_of_a_task_starts_free_and_moves_the_hole():
    task = load_task(PEG_TASK)
    for ps in _plants(task, 2.0):
        plant = ps.plant
        assert isinstance(plant, Task) and len(plant.steps) == len(task.steps)
        first = plant.step_problem(0)
        assert penetration_depth(first, plant.start) <= task.tol
        assert detect_contacts(first.mobile, first.fixed, plant.start, 10 * task.tol, first.mu, first.rho) == []
        assert not np.allclose(plant.base.fixed[0].vertices, task.base.fixed[0].vertices)
        lo, hi = task.uncertainty.scaled(2.0, task.mu).mu
        assert lo <= plant.base.mu <= hi


@pytest.mark.slow
def test_sweep_cli_writes_csv_summary_and_plots(tmp_path):
    cmd = [sys.executable, "-m", "synth", "sweep", str(PEG_TASK), "--samples", "2", "--workers", "1", "--seed", "3",
           "--scales", "1,2", "--methods", "closed-form", "--start-error", "0.01,0.01,0.02", "--out", str(tmp_path),
           "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    doc = json.loads(out)
    assert doc["kind"] == "task" and doc["samples"] == 2 and doc["start_error"] == [0.01, 0.01, 0.02]
    assert set(doc["methods"]) == {"closed-form"}
    for key in ("csv", "summary", "success_plot", "margins_plot"):
        assert Path(doc["files"][key]).exists()
    with open(doc["files"]["csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and [r["scale"] for r in rows] == ["1.0", "2.0"]
    for col in ("mu", "fixed0_theta", "fixed0_shift", "grasp_theta", "grasp_shift", "start_dx", "start_dy",
                "start_dphi", "success", "reason", "min_normal_force", "final_error", "control_steps"):
        assert col in rows[0]
    assert json.loads(Path(doc["files"]["summary"]).read_text())["methods"] == doc["methods"]
    assert isinstance(load_source(PEG_TASK), Task)


# --------------------------------------------------------------------------------------------
# Records, resume and interruption (the CLI side is in test_interrupt.py)
# --------------------------------------------------------------------------------------------


def _box_file():
    return load_source(ROOT / "problems" / "box-on-table.toml")


def test_records_resumed_in_any_order_give_the_uninterrupted_sweep(tmp_path):
    """Samples 4, 1, 3 recorded out of order (1 twice), then resume=True: the rows, CSV and summary of an
    uninterrupted in-process sweep; only samples 0 and 2 run again."""
    src = _box_file()
    kw = dict(seed=7, scales=(0.5, 2.0), methods=("closed-form",))
    ref = sweep(src, 5, workers=1, **kw)
    specs = sample_specs(src, 5, **kw)
    rec = tmp_path / "samples.jsonl"
    log = SampleRecords.create(rec, sweep_header(src, specs, 7, 5, (0.5, 2.0)))
    for i in (4, 1, 3, 1):
        log.append(i, run_sample(specs[i]))
    log.close()
    assert [json.loads(ln).get("sample") for ln in rec.read_text().splitlines()] == [None, 4, 1, 3]
    res = sweep(src, 5, workers=1, records=rec, resume=True, **kw)
    assert res.resumed == 3 and not res.partial
    assert res.csv_text() == ref.csv_text()
    assert res.summary() == ref.summary()
    assert sorted(json.loads(ln)["sample"] for ln in rec.read_text().splitlines()[1:]) == [0, 1, 2, 3, 4]


def test_a_torn_last_record_is_cut_off_and_its_sample_run_again(tmp_path):
    """A crash while a line was written leaves half a line: resume drops it and reruns that sample."""
    src = _box_file()
    kw = dict(seed=2, scales=(1.0,), methods=("closed-form",))
    rec = tmp_path / "samples.jsonl"
    ref = sweep(src, 3, workers=1, records=rec, **kw)
    lines = rec.read_bytes().splitlines(keepends=True)
    rec.write_bytes(b"".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    res = sweep(src, 3, workers=1, records=rec, resume=True, **kw)
    assert res.resumed == 2 and res.csv_text() == ref.csv_text()
    assert all(json.loads(ln) for ln in rec.read_text().splitlines())


def test_resume_refuses_records_of_another_sweep(tmp_path):
    """Another seed, scale list or method list: InputError naming each difference; no records: InputError."""
    src = _box_file()
    rec = tmp_path / "samples.jsonl"
    sweep(src, 2, workers=1, seed=1, scales=(1.0,), methods=("closed-form",), records=rec)
    with pytest.raises(InputError, match=r"seed 1 there, 2 here; scales \[1.0\] there, \[1.0, 2.0\] here"):
        sweep(src, 2, workers=1, seed=2, scales=(1.0, 2.0), methods=("closed-form",), records=rec, resume=True)
    with pytest.raises(InputError, match=r"methods \['closed-form'\] there, \['qp'\] here"):
        sweep(src, 2, workers=1, seed=1, scales=(1.0,), methods=("qp",), records=rec, resume=True)
    with pytest.raises(InputError, match="no records"):
        sweep(src, 2, workers=1, records=tmp_path / "none.jsonl", resume=True)


@pytest.mark.slow
def test_an_interrupted_sweep_raises_with_its_partial_result(tmp_path, monkeypatch):
    """A KeyboardInterrupt in sample 2 (of 5, in process): Interrupted carries samples 0 and 1, recorded, and the
    summary, CSV and plot titles say partial: 2 of 5 samples."""
    import synth.analysis.sweep as sw

    src = _box_file()
    real = sw.run_sample

    def run(spec):
        if spec.index == 2:
            raise KeyboardInterrupt
        return real(spec)

    monkeypatch.setattr(sw, "run_sample", run)
    rec = tmp_path / "samples.jsonl"
    with pytest.raises(Interrupted) as info:
        sweep(src, 5, workers=1, seed=3, scales=(1.0,), methods=("closed-form",), records=rec)
    res = info.value.result
    assert isinstance(info.value, KeyboardInterrupt) and (info.value.done, info.value.total) == (2, 5)
    assert [r["sample"] for r in res.rows] == [0, 1] and res.partial and res.samples_done == 2
    s = res.summary()
    assert s["partial"] is True and s["samples_done"] == 2 and s["samples"] == 5
    assert "partial: 2 of 5 samples" in summary_text(s)
    assert res.csv_text().startswith("# partial: 2 of 5 samples")
    assert "partial: 2 of 5 samples" in plot_success(res).axes[0].get_title()
    assert "partial: 2 of 5 samples" in plot_margins(res).texts[0].get_text()
    assert [json.loads(ln)["sample"] for ln in rec.read_text().splitlines()[1:]] == [0, 1]
    monkeypatch.setattr(sw, "run_sample", real)
    done = sweep(src, 5, workers=1, seed=3, scales=(1.0,), methods=("closed-form",), records=rec, resume=True)
    assert done.resumed == 2 and not done.partial and "partial" not in done.csv_text()


@pytest.mark.slow
def test_a_sweep_interrupted_before_any_sample_writes_empty_partial_outputs(tmp_path, monkeypatch):
    """Ctrl-C before the first sample finishes: Interrupted with no rows; the outputs are still written (no
    warning, e.g. of an empty plot legend) and say partial: 0 of 3 samples."""
    import synth.analysis.sweep as sw

    def run(spec):
        raise KeyboardInterrupt

    monkeypatch.setattr(sw, "run_sample", run)
    with pytest.raises(Interrupted) as info:
        sweep(_box_file(), 3, workers=1, methods=("closed-form", "qp"))
    res = info.value.result
    assert res.rows == [] and res.samples_done == 0
    files = write_sweep(res, tmp_path / "d")
    assert json.loads(Path(files["summary"]).read_text())["samples_done"] == 0
    assert Path(files["csv"]).read_text().startswith("# partial: 0 of 3 samples")


@pytest.mark.slow
def test_a_dask_worker_killed_mid_run_gives_the_local_results(tmp_path):
    """Two worker processes, one SIGKILLed after a few samples: the scheduler reruns its tasks and the rows are
    those of the in-process run."""
    distributed = pytest.importorskip("distributed")
    import os
    import signal
    import threading
    import time

    src = _box_file()
    kw = dict(seed=9, scales=(0.5, 1.0), methods=("closed-form",))
    ref = sweep(src, 60, workers=1, **kw)
    rec = tmp_path / "samples.jsonl"
    killed: list[int] = []
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0",
                                  host="127.0.0.1") as cl, distributed.Client(cl) as client:
        pids = list(client.run(os.getpid).values())

        def kill_one() -> None:
            end = time.monotonic() + 60
            while time.monotonic() < end:
                if rec.exists() and len(rec.read_text().splitlines()) > 4:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
                time.sleep(0.02)

        t = threading.Thread(target=kill_one)
        t.start()
        res = sweep(src, 60, scheduler=cl.scheduler_address, records=rec, **kw)
        t.join()
    assert killed
    assert res.csv_text() == ref.csv_text()
