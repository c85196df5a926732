"""Output files: atomic writes (never a half-written file), the manifest that removes a previous run's files and
only those, and the --out destination checked before any computation."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from synth.io.outputs import MANIFEST, OutputDir, OutputError, atomic_path, atomic_write, check_out_dir

ROOT = Path(__file__).resolve().parents[2]
BOX = ROOT / "problems" / "box-on-table.toml"
CHAMFER = ROOT / "problems" / "peg-at-chamfer.toml"
TIPPING = ROOT / "problems" / "box-tipping-over-table-edge.toml"
PEG_TASK = ROOT / "tasks" / "peg-in-hole-chamfer.toml"


def synth(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout)


# --------------------------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------------------------


def test_a_writer_killed_mid_way_leaves_the_previous_file_whole(tmp_path):
    """SIGKILL while 100 kB of the new content are written (and flushed) through atomic_path: the target still
    holds the old content, complete; the new bytes are only in the temporary file next to it."""
    target = tmp_path / "out.bin"
    target.write_bytes(b"old content\n")
    code = ("import sys, time\nfrom synth.io.outputs import atomic_path\n"
            f"with atomic_path({str(target)!r}) as tmp:\n"
            "    fh = open(tmp, 'wb'); fh.write(b'x' * 100000); fh.flush()\n"
            "    print(tmp, flush=True); time.sleep(60)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        tmp = Path(p.stdout.readline().strip())
        assert tmp.stat().st_size == 100000            # half-way: the new bytes are on disk, in the temp file
        assert target.read_bytes() == b"old content\n"
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=30)
        p.stdout.close()
    assert target.read_bytes() == b"old content\n"
    assert tmp.parent == tmp_path and tmp.name.startswith(".out.bin.") and tmp.name.endswith(".tmp.bin")


def test_a_failed_write_keeps_the_target_and_leaves_no_temporary_file(tmp_path):
    """An exception inside atomic_path: the target is unchanged and the temporary file is removed."""
    target = tmp_path / "a.txt"
    atomic_write(target, "first\n")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("second, half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "first\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_an_atomic_write_replaces_the_file_with_the_mode_of_a_new_file(tmp_path):
    """atomic_write gives the new content and the permissions open() would (not mkstemp's 0600)."""
    atomic_write(tmp_path / "b.txt", b"\x00\x01")
    ref = tmp_path / "ref.txt"
    ref.write_bytes(b"")
    assert (tmp_path / "b.txt").read_bytes() == b"\x00\x01"
    assert (tmp_path / "b.txt").stat().st_mode == ref.stat().st_mode


def _record_replaces(monkeypatch):
    import synth.io.outputs as outputs

    calls: list[tuple[Path, Path]] = []
    real = os.replace

    def replace(src, dst):
        calls.append((Path(src), Path(dst)))
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace)
    return calls


@pytest.mark.slow
def test_every_sweep_output_is_renamed_into_place(tmp_path, monkeypatch):
    """samples.csv, summary.json and both plots (and the manifest) each come from a temporary file in the same
    directory, renamed over the target."""
    from synth.analysis.sweep import sweep
    from synth.io.task_file import load_source
    from synth.report.sweep import write_sweep

    res = sweep(load_source(BOX), 2, workers=1, methods=("closed-form",), scales=(1.0,))
    calls = _record_replaces(monkeypatch)
    files = write_sweep(res, tmp_path / "d")
    targets = {dst for _, dst in calls}
    for f in files.values():
        assert Path(f) in targets
    for src, dst in calls:
        assert src.parent == dst.parent and src.name.startswith(f".{dst.name}.") and ".tmp" in src.name
        assert not src.exists()
    assert not [p for p in (tmp_path / "d").iterdir() if ".tmp" in p.name]


@pytest.mark.slow
def test_every_report_file_is_renamed_into_place(tmp_path, monkeypatch):
    """index.html, report.md, report.json and every picture of `compare` are written through a temporary file."""
    from synth.report.results import Report
    from synth.report.run import run_all, write_report

    reps, jobs = run_all([str(CHAMFER)], jobs=1, progress=False)
    calls = _record_replaces(monkeypatch)
    files = write_report(Report(reps, 0.0, jobs), tmp_path / "rep")
    targets = {dst for _, dst in calls}
    pictures = list((tmp_path / "rep" / "img").iterdir())
    assert len(pictures) == 5  # the situation; the path and the time plots of both closed loops
    for f in [*files.values(), *pictures]:
        assert Path(f) in targets
    assert all(src.parent == dst.parent and ".tmp" in src.name for src, dst in calls)


# --------------------------------------------------------------------------------------------
# The manifest: a new run removes its previous run's files, and only those
# --------------------------------------------------------------------------------------------


def test_a_new_run_removes_the_files_of_the_previous_run_of_its_group_only(tmp_path):
    """Files listed for the group go; the user's files, another group's files and the files of this run stay."""
    d = tmp_path / "out"
    first = OutputDir(d, "compare")
    first.write_text("index.html", "old")
    first.write_bytes("img/01-a-situation.png", b"png")
    other = OutputDir(d, "sweep")
    other.write_text("summary.json", "{}")
    (d / "notes.txt").write_text("mine")
    (d / "img" / "mine.png").write_bytes(b"mine")
    second = OutputDir(d, "compare")
    assert not (d / "index.html").exists() and not (d / "img" / "01-a-situation.png").exists()
    assert (d / "notes.txt").read_text() == "mine" and (d / "img" / "mine.png").read_bytes() == b"mine"
    assert (d / "summary.json").exists()
    second.write_text("index.html", "new")
    doc = json.loads((d / MANIFEST).read_text())
    assert doc["groups"] == {"compare": ["index.html"], "sweep": ["summary.json"]}


def test_kept_files_survive_and_paths_outside_the_directory_are_never_removed(tmp_path):
    """keep= carries a file over to the new run; a manifest entry that leaves the directory is ignored."""
    d = tmp_path / "out"
    od = OutputDir(d, "sweep")
    od.write_text("samples.jsonl", "records")
    outside = tmp_path / "precious.txt"
    outside.write_text("keep me")
    doc = json.loads((d / MANIFEST).read_text())
    doc["groups"]["sweep"] += ["../precious.txt", str(outside)]
    (d / MANIFEST).write_text(json.dumps(doc))
    again = OutputDir(d, "sweep", keep=("samples.jsonl",))
    assert (d / "samples.jsonl").read_text() == "records" and again.files == ["samples.jsonl"]
    assert outside.read_text() == "keep me"


def test_a_damaged_manifest_removes_nothing(tmp_path):
    """A manifest that is not JSON is ignored: no file is removed."""
    d = tmp_path / "out"
    d.mkdir()
    (d / "index.html").write_text("x")
    (d / MANIFEST).write_text("{not json")
    OutputDir(d, "compare")
    assert (d / "index.html").read_text() == "x"


@pytest.mark.slow
def test_compare_into_a_used_directory_keeps_no_stale_pictures(tmp_path):
    """`compare` of two problems then of one into the same --out: img/ holds the new report's pictures and the
    user's file only, report.json lists one problem."""
    from synth.cli import main

    out = tmp_path / "rep"
    assert main(["compare", str(TIPPING), str(CHAMFER), "--out", str(out), "--jobs", "1", "--quiet",
                 "--engine", "none"]) == 0
    before = {f.name for f in (out / "img").iterdir()}
    assert any(n.startswith("02-") for n in before)
    (out / "img" / "my-sketch.png").write_bytes(b"not synth's")
    (out / "README.txt").write_text("my notes")
    assert main(["compare", str(CHAMFER), "--out", str(out), "--jobs", "1", "--quiet", "--engine", "none"]) == 0
    after = {f.name for f in (out / "img").iterdir()}
    assert after - {"my-sketch.png"} == {"01-peg-at-chamfer-situation.png", "01-peg-at-chamfer-sim-closed-form.png",
                                         "01-peg-at-chamfer-sim-qp.png", "01-peg-at-chamfer-time-closed-form.png",
                                         "01-peg-at-chamfer-time-qp.png"}
    assert "my-sketch.png" in after and (out / "README.txt").read_text() == "my notes"
    doc = json.loads((out / "report.json").read_text())
    assert [q["path"] for q in doc["problems"]] == [str(CHAMFER)] and doc["partial"] is False


@pytest.mark.slow
def test_simulate_into_a_used_directory_replaces_its_previous_trajectory(tmp_path, capsys):
    """`simulate --format csv` then `--format jsonl` of the same problem: the csv of the first run is removed,
    another problem's files stay."""
    from synth.cli import main

    out = tmp_path / "sim"
    args = ["--method", "closed-form", "--out", str(out)]
    assert main(["simulate", str(CHAMFER), *args]) == 0
    assert main(["simulate", str(TIPPING), *args]) == 0
    assert main(["simulate", str(CHAMFER), *args, "--format", "jsonl"]) == 0
    names = {f.name for f in out.iterdir() if not f.name.startswith(".")}
    chamfer = {n for n in names if n.startswith("peg-at-chamfer")}
    assert chamfer == {"peg-at-chamfer-closed-form.jsonl", "peg-at-chamfer-closed-form.png",
                       "peg-at-chamfer-closed-form-time.png"}
    assert len(names - chamfer) == 3   # the tipping box's csv, picture and time plots


# --------------------------------------------------------------------------------------------
# --out is checked before any computation
# --------------------------------------------------------------------------------------------


def test_check_out_dir_names_the_option_and_the_path(tmp_path, monkeypatch):
    """An existing file, a path below a file, and a directory where no file can be created: OutputError (an
    InputError) naming the option and the path."""
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(OutputError, match=r"^--out .*file\.txt: exists and is not a directory"):
        check_out_dir(f)
    with pytest.raises(OutputError, match=r"^--dir .*file\.txt/sub: cannot create the directory"):
        check_out_dir(f / "sub", "--dir")

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(OutputError, match=r"^--out .*ro: cannot write in the directory \(Permission denied\)"):
        check_out_dir(tmp_path / "ro")
    assert issubclass(OutputError, ValueError)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root writes in read-only directories")
def test_a_read_only_directory_is_refused(tmp_path):
    """A directory without write permission is refused by the probe."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="cannot write in the directory"):
            check_out_dir(ro)
    finally:
        ro.chmod(0o700)


COMMANDS = {
    "sweep": (["sweep", str(BOX), "--samples", "3", "--workers", "1"], "synth.analysis.sweep", "sweep"),
    "compare": (["compare", str(CHAMFER), "--jobs", "1"], "synth.report.run", "run_all"),
    "simulate": (["simulate", str(CHAMFER)], "synth.analysis.simulation", "simulate"),
    "task": (["task", str(PEG_TASK), "--method", "closed-form"], "synth.analysis.task", "run_task"),
}


@pytest.mark.parametrize("where", ["existing-file", "below-a-file"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_bad_out_fails_before_computing_with_a_one_line_error(tmp_path, monkeypatch, capsys, command, where):
    """--out naming an existing file, or a directory below a file: exit 1 with one line naming --out and the path,
    and the computation is never started (its function, replaced by one that fails the test, is not called)."""
    import importlib

    from synth.cli import main

    args, module, name = COMMANDS[command]

    def computed(*a, **k):
        raise AssertionError(f"{command} computed before checking --out")

    monkeypatch.setattr(importlib.import_module(module), name, computed)
    f = tmp_path / "taken.txt"
    f.write_text("x")
    dest = f if where == "existing-file" else f / "sub"
    assert main([*args, "--out", str(dest)]) == 1
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --out {dest}: "), cap.err
    assert cap.out == "" and f.read_text() == "x"


def test_a_bad_out_is_a_one_line_error_of_the_command(tmp_path):
    """The command itself (a 100,000-sample sweep, which would run for hours if the check came after it): exit 1
    at once, one line on stderr, no traceback."""
    f = tmp_path / "taken.txt"
    f.write_text("x")
    p = synth("sweep", str(BOX), "--samples", "100000", "--workers", "1", "--out", str(f), cwd=tmp_path, timeout=60)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert p.stderr == f"error: --out {f}: exists and is not a directory; give a directory (it is created if " \
                       "missing)\n"
