"""Long runs that survive Ctrl-C: `synth sweep` and `synth compare` in a subprocess of their own session, sent SIGINT
mid-run (to the whole process group, as a terminal does, or to the parent only), exit 130 without a traceback,
stop their workers, and keep every finished sample on disk; `--resume` finishes the run with the uninterrupted
run's results; a Dask scheduler that cannot be reached or dies mid-run gives a clear error."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "problems" / "box-on-table.toml"
CHAMFER = ROOT / "problems" / "peg-at-chamfer.toml"


def _default_sigint() -> None:
    """In the child before exec: SIGINT back to its default, as a terminal starts a program. A test runner started
    in the background of a non-interactive shell inherits SIGINT ignored (POSIX), and an ignored SIGINT stays
    ignored across exec, so without this the run under test would never see the Ctrl-C the test sends."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class Run:
    """A `python -m synth ...` in a new session (its own process group), its output collected by threads."""

    def __init__(self, args: list[str], cwd: Path, env: dict[str, str] | None = None) -> None:
        self.p = subprocess.Popen([sys.executable, "-m", "synth", *args], cwd=cwd, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, start_new_session=True, env={**os.environ, **(env or {})},
                                  preexec_fn=_default_sigint)
        self.out = bytearray()
        self.err = bytearray()
        self.readers = [threading.Thread(target=self._read, args=(s, b), daemon=True)
                        for s, b in ((self.p.stdout, self.out), (self.p.stderr, self.err))]
        for t in self.readers:
            t.start()

    @staticmethod
    def _read(stream, buf: bytearray) -> None:
        while chunk := os.read(stream.fileno(), 65536):
            buf.extend(chunk)

    @property
    def stderr(self) -> str:
        """What the run wrote on stderr so far."""
        return self.err.decode(errors="replace")

    def wait_for(self, cond: Callable[[], bool], timeout: float = 90) -> None:
        """Poll ``cond`` until it holds; fail if the run ends first."""
        end = time.monotonic() + timeout
        while not cond():
            assert self.p.poll() is None, f"ended before the interrupt: {self.p.returncode}\n{self.stderr}"
            assert time.monotonic() < end, "condition not reached"
            time.sleep(0.05)

    def interrupt(self, target: str = "group") -> None:
        """SIGINT to the whole process group (``"group"``, a terminal's Ctrl-C) or to the parent only."""
        if target == "group":
            os.killpg(self.p.pid, signal.SIGINT)     # a terminal's Ctrl-C
        else:
            self.p.send_signal(signal.SIGINT)

    def finish(self, timeout: float = 60) -> tuple[int, str, str]:
        """Exit code, stdout, stderr; the whole group is killed (and the test fails) if it does not end."""
        try:
            rc = self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.p.pid, signal.SIGKILL)
            self.p.wait()
            pytest.fail(f"still running {timeout} s after the interrupt\n{self.stderr}")
        for t in self.readers:
            t.join(timeout=10)
        self.p.stdout.close()
        self.p.stderr.close()
        return rc, self.out.decode(errors="replace"), self.stderr


def group_is_gone(pgid: int, timeout: float = 10) -> bool:
    """No process of the group is left (the workers stopped with the parent)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def samples_in(records: Path) -> list[int]:
    """Indices of the sample records, in file order."""
    if not records.exists():
        return []
    lines = records.read_text().splitlines()
    return [json.loads(ln)["sample"] for ln in lines[1:] if ln.endswith("}")]


def sweep_args(out: Path | None, samples: int, workers: int, *extra: str) -> list[str]:
    args = ["sweep", str(BOX), "--samples", str(samples), "--workers", str(workers), "--methods", "closed-form",
            "--seed", "5", "--scales", "0.5,1,2", *extra]
    return args + (["--out", str(out)] if out is not None else [])


def check_partial_outputs(out: Path, k: int, n: int) -> None:
    """summary.json, samples.csv and the records agree on k of n samples, marked partial."""
    s = json.loads((out / "summary.json").read_text())
    assert s["partial"] is True and s["samples_done"] == k and s["samples"] == n
    assert s["methods"]["closed-form"]["overall"]["n"] == k
    lines = (out / "samples.csv").read_text().splitlines()
    assert lines[0].startswith(f"# partial: {k} of {n} samples")
    assert len(lines) == 2 + k          # the note, the header, one row per sample (one method)
    assert sorted(int(ln.split(",")[0]) for ln in lines[2:]) == sorted(samples_in(out / "samples.jsonl"))


# --------------------------------------------------------------------------------------------
# sweep
# --------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(("workers", "target"), [(1, "group"), (2, "group"), (2, "parent")])
def test_ctrl_c_stops_a_sweep_keeps_every_finished_sample_and_exits_130(tmp_path, workers, target):
    """SIGINT mid-run: exit 130, no traceback, no process of the run left, the kept samples named on stderr, and
    the records, CSV and summary hold exactly those samples, marked partial."""
    from synth.analysis.sweep import run_sample, sample_specs
    from synth.io.task_file import load_source

    out = tmp_path / "d"
    run = Run(sweep_args(out, 2000, workers), tmp_path)
    run.wait_for(lambda: len(samples_in(out / "samples.jsonl")) >= 3)
    run.interrupt(target)
    rc, stdout, stderr = run.finish()
    assert rc == 130, stderr
    assert "Traceback" not in stderr
    assert group_is_gone(run.p.pid)
    done = samples_in(out / "samples.jsonl")
    k = len(done)
    assert len(set(done)) == k and 3 <= k < 2000
    assert f"interrupted: kept {k} of 2000 samples in {out / 'samples.jsonl'}" in stderr
    assert f"partial: {k} of 2000 samples" in stdout
    check_partial_outputs(out, k, 2000)
    # a record is the sample itself: the same rows as running that sample alone
    i = min(done)
    spec = sample_specs(load_source(BOX), 2000, seed=5, scales=(0.5, 1, 2), methods=("closed-form",))[i]
    lines = (out / "samples.jsonl").read_text().splitlines()
    rec = next(json.loads(ln) for ln in lines[1:] if json.loads(ln)["sample"] == i)
    assert json.dumps(rec["rows"]) == json.dumps(run_sample(spec))


@pytest.mark.slow
def test_ctrl_c_without_out_prints_the_partial_summary(tmp_path):
    """Without --out, SIGINT still exits 130 cleanly and prints the summary of the samples that finished."""
    run = Run(sweep_args(None, 2000, 2), tmp_path, env={"SYNTH_PROGRESS": "1"})
    run.wait_for(lambda: re.search(rb"\] ([3-9]|\d\d+)/2000", run.err) is not None)   # the progress bar
    run.interrupt()
    rc, stdout, stderr = run.finish()
    assert rc == 130 and "Traceback" not in stderr
    assert group_is_gone(run.p.pid)
    k = int(stdout.split("partial: ")[1].split(" of 2000 samples")[0])
    assert k >= 3 and f"interrupted: {k} of 2000 samples finished (not saved: no --out)" in stderr


@pytest.mark.slow
def test_an_interrupted_then_resumed_sweep_equals_an_uninterrupted_one(tmp_path):
    """Ctrl-C after a few samples (two workers), then --resume (one worker): the CSV is byte-for-byte the one of
    an uninterrupted run, the summary field-for-field apart from the executor, timing and file names."""
    n = 80
    ref, out = tmp_path / "ref", tmp_path / "d"
    p = subprocess.run([sys.executable, "-m", "synth", *sweep_args(ref, n, 2)], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    run = Run(sweep_args(out, n, 2), tmp_path)
    run.wait_for(lambda: len(samples_in(out / "samples.jsonl")) >= 3)
    run.interrupt()
    rc, _, stderr = run.finish()
    assert rc == 130, stderr
    k = len(samples_in(out / "samples.jsonl"))
    assert k < n
    p = subprocess.run([sys.executable, "-m", "synth", *sweep_args(out, n, 1), "--resume"], capture_output=True,
                       text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    assert f"resumed: {k} of {n} samples were in" in p.stderr
    assert (out / "samples.csv").read_bytes() == (ref / "samples.csv").read_bytes()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (out, ref))
    for s in (a, b):
        for key in ("executor", "wall_time_s", "files"):
            s.pop(key)
    assert a == b and a["partial"] is False
    assert sorted(samples_in(out / "samples.jsonl")) == list(range(n))


@pytest.mark.slow
def test_resume_refuses_a_sweep_with_other_parameters(tmp_path):
    """--resume with another seed or another file: exit 1, one line saying what differs; the records are kept."""
    out = tmp_path / "d"
    p = subprocess.run([sys.executable, "-m", "synth", *sweep_args(out, 3, 1)], capture_output=True, text=True,
                       cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    before = (out / "samples.jsonl").read_bytes()
    args = sweep_args(out, 3, 1, "--resume")
    args[args.index("--seed") + 1] = "6"
    p = subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert p.stderr.startswith("error: --resume: ") and "seed 5 there, 6 here" in p.stderr
    other = tmp_path / "box.toml"
    other.write_text(BOX.read_text() + "\n# edited\n")
    args = sweep_args(out, 3, 1, "--resume")
    args[1] = str(other)
    p = subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 1 and "file content (SHA-256)" in p.stderr
    assert (out / "samples.jsonl").read_bytes() == before
    p = subprocess.run([sys.executable, "-m", "synth", *sweep_args(None, 3, 1, "--resume")], capture_output=True,
                       text=True, cwd=tmp_path)
    assert p.returncode == 1 and "--resume needs --out" in p.stderr


# --------------------------------------------------------------------------------------------
# compare
# --------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_stops_compare_and_writes_the_finished_problems_marked_partial(tmp_path, jobs):
    """`compare` over twelve problems, SIGINT after the first finished: exit 130, no traceback, no worker left, and
    the report (HTML, Markdown, JSON, pictures) holds the finished problems, marked partial."""
    out = tmp_path / "rep"
    run = Run(["compare", *[str(CHAMFER)] * 12, "--out", str(out), "--jobs", str(jobs), "--engine", "none"], tmp_path)
    run.wait_for(lambda: b"[1/12]" in run.err)
    run.interrupt()
    rc, _, stderr = run.finish()
    assert rc == 130, stderr
    assert "Traceback" not in stderr
    assert group_is_gone(run.p.pid)
    k = sum(1 for ln in stderr.splitlines() if ln.startswith("["))
    assert 1 <= k < 12
    assert f"interrupted: wrote the report of the {k} of 12 problems that finished, marked partial" in stderr
    doc = json.loads((out / "report.json").read_text())
    assert doc["partial"] is True and doc["problems_total"] == 12 and len(doc["problems"]) == k
    note = f"partial: {k} of 12 problems"
    html = (out / "index.html").read_text()
    assert note in html.split("</title>")[0] and (out / "report.md").read_text().startswith("# synth: ")
    assert note in (out / "report.md").read_text().splitlines()[0]
    slugs = {p["slug"] for p in doc["problems"]}
    pictures = list((out / "img").iterdir())
    # per problem: the situation, and the path and time plots of each closed-loop run (closed-form, qp)
    assert len(pictures) == 5 * k
    assert all(re.sub(r"-(situation|sim-[a-z-]+|time-[a-z-]+)\.png$", "", f.name) in slugs for f in pictures)


# --------------------------------------------------------------------------------------------
# Dask
# --------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_an_unreachable_scheduler_fails_quickly_naming_its_address(tmp_path):
    """--scheduler tcp://127.0.0.1:1 (nothing listens): exit 1 with one line naming the address, no traceback."""
    pytest.importorskip("distributed")
    p = subprocess.run([sys.executable, "-m", "synth", *sweep_args(None, 2, 1, "--scheduler", "tcp://127.0.0.1:1")],
                       capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert p.stderr.startswith("error: cannot reach the Dask scheduler at tcp://127.0.0.1:1 within 5 s")


CLUSTER = """
import time
from distributed import LocalCluster
cl = LocalCluster(n_workers=1, processes=False, threads_per_worker=1, dashboard_address=":0", scheduler_port=0,
                  protocol="tcp://", host="127.0.0.1")
print(cl.scheduler_address, flush=True)
while True:
    time.sleep(1)
"""


@pytest.fixture
def cluster(tmp_path) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    """A Dask scheduler and one worker in a subprocess of their own (free port, no dashboard): kill it to lose
    the scheduler."""
    pytest.importorskip("distributed")
    p = subprocess.Popen([sys.executable, "-c", CLUSTER], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                         text=True, cwd=tmp_path)
    try:
        address = p.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:"), address
        yield address, p
    finally:
        p.kill()
        p.wait(timeout=30)
        p.stdout.close()


@pytest.mark.slow
def test_a_scheduler_lost_mid_run_is_a_clear_error_and_resume_finishes(tmp_path, cluster):
    """The scheduler dies after a few samples: exit 1 with a message naming it, the finished samples stay in the
    records, and --resume (on local workers) finishes with the CSV of an uninterrupted run."""
    from synth.analysis.sweep import sweep
    from synth.io.task_file import load_source

    address, proc = cluster
    n, out = 80, tmp_path / "d"
    run = Run(sweep_args(out, n, 1, "--scheduler", address), tmp_path)
    run.wait_for(lambda: len(samples_in(out / "samples.jsonl")) >= 3)
    proc.kill()
    rc, _, stderr = run.finish()
    assert rc == 1 and "Traceback" not in stderr
    assert f"error: lost the Dask scheduler at {address} mid-run" in stderr
    k = len(samples_in(out / "samples.jsonl"))
    assert 3 <= k < n
    p = subprocess.run([sys.executable, "-m", "synth", *sweep_args(out, n, 2), "--resume"], capture_output=True,
                       text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    ref = sweep(load_source(BOX), n, seed=5, workers=2, scales=(0.5, 1, 2), methods=("closed-form",))
    assert (out / "samples.csv").read_bytes() == ref.csv_text().encode()


@pytest.mark.slow
def test_ctrl_c_stops_a_dask_sweep_and_keeps_its_samples(tmp_path, cluster):
    """SIGINT during a Dask run: exit 130, no traceback, the finished samples in the records and outputs."""
    address, _ = cluster
    out = tmp_path / "d"
    run = Run(sweep_args(out, 2000, 1, "--scheduler", address), tmp_path)
    run.wait_for(lambda: len(samples_in(out / "samples.jsonl")) >= 3)
    run.interrupt()
    rc, _, stderr = run.finish()
    assert rc == 130 and "Traceback" not in stderr
    assert group_is_gone(run.p.pid)
    k = len(samples_in(out / "samples.jsonl"))
    assert f"interrupted: kept {k} of 2000 samples" in stderr
    check_partial_outputs(out, k, 2000)
