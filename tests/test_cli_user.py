"""The command line from a user's side: every option has help text, every command that writes files ends by naming
every file it wrote, a task file given to ``check`` is named as one, and a goal off the contacts is reported by
``check`` and moved onto them by ``--project-goal``."""

from __future__ import annotations

import argparse
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from synth import Pose, load_problem, write_problem
from synth.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
CORNER = ROOT / "problems" / "corner-on-table-tilted.toml"
TASK = ROOT / "tasks" / "peg-in-hole-chamfer.toml"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    """``synth ARGV`` in this process: exit status and standard output."""
    capsys.readouterr()
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().out


def subparsers() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_every_option_of_every_subcommand_has_help_text_and_shows_its_default():
    """Each argument of each subcommand has a help text; the help of one with a default value shows it."""
    missing, no_default = [], []
    for name, parser in subparsers().items():
        formatter = parser._get_formatter()
        for a in parser._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            flag = a.option_strings[-1] if a.option_strings else a.dest
            if not (a.help or "").strip() or a.help == argparse.SUPPRESS:
                missing.append(f"{name} {flag}")
            elif a.option_strings and a.default not in (None, False, argparse.SUPPRESS, "") and a.nargs != 0:
                if "default" not in (formatter._get_help_string(a) or ""):
                    no_default.append(f"{name} {flag} (default {a.default!r})")
    assert not missing, "options without help text: " + ", ".join(missing)
    assert not no_default, "defaults not shown in --help: " + ", ".join(no_default)


def _written(out: Path) -> list[Path]:
    """The files a run wrote under ``out`` (not the hidden bookkeeping of synth.io.outputs.OutputDir)."""
    return sorted(p for p in out.rglob("*") if p.is_file() and not p.name.startswith("."))


def _named(paths: list[Path], stdout: str) -> list[Path]:
    """The written files that the output names neither by their path nor by their directory."""
    return [p for p in paths if str(p) not in stdout and str(p.parent) + " " not in stdout + " "
            and f"{p.parent}\n" not in stdout + "\n" and str(p.parent) not in stdout.split()]


@pytest.mark.slow
@pytest.mark.parametrize("argv", [
    ("simulate", CORNER, "--max-steps", "30"),
    ("task", TASK),
    ("sweep", CORNER, "--samples", "2", "--workers", "1", "--scales", "1"),
    ("compare", CORNER, "--quiet"),
], ids=["simulate", "task", "sweep", "compare"])
def test_every_command_that_writes_files_names_every_file_it_wrote(argv: tuple[str, ...], tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]):
    """With --out DIR, the text output ends by naming every file written under DIR (or the folder of its pictures)."""
    out = tmp_path / "out"
    code, stdout = run(capsys, *argv, "--out", out)
    assert code in (0, 3)
    written = _written(out)
    assert written, "nothing written"
    assert "wrote " in stdout.strip().splitlines()[-1]
    assert not _named(written, stdout), f"not named in the output: {_named(written, stdout)}\n{stdout[-1500:]}"


def test_check_names_a_task_file_as_one_and_says_how_to_run_it(capsys: pytest.CaptureFixture[str]):
    """``synth check`` on a task file validates it as a task and points to ``synth task`` (no unknown-field error)."""
    code, stdout = run(capsys, "check", TASK)
    assert code == 0
    assert "a task file" in stdout and f"synth task {TASK}" in stdout and "unknown field" not in stdout


def _off_goal_file(tmp_path: Path, dy: float = 0.021) -> Path:
    p = load_problem(CORNER)
    g = p.goal
    return write_problem(replace(p, goal=Pose(g.x, g.y + dy, g.phi)), tmp_path / "off.toml")


def test_check_reports_a_goal_off_the_contacts_and_project_goal_prints_one_on_them(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """A goal 0.021 above the table: ``check`` says it is not on the contact, with its gap, and what the motion
    will do; ``--project-goal`` prints a [goal] table which, pasted into the file, is on the contact."""
    path = _off_goal_file(tmp_path)
    code, stdout = run(capsys, "check", path)
    assert code == 0
    assert "NOT on the contacts" in stdout and "+0.021" in stdout and "step limit" in stdout
    assert "--project-goal" in stdout
    code, stdout = run(capsys, "check", path, "--project-goal")
    table = tomllib.loads(stdout.split("paste it into the file):", 1)[1].split("\n\n", 1)[0])
    moved = load_problem(path).with_goal_on_contacts()
    assert (table["goal"]["x"], table["goal"]["y"], table["goal"]["phi"]) == (moved.goal.x, moved.goal.y,
                                                                               moved.goal.phi)
    assert math.hypot(table["goal"]["x"] - load_problem(path).goal.x,
                      table["goal"]["y"] - load_problem(path).goal.y) == pytest.approx(0.021, rel=1e-9)
    text = path.read_text()
    g = load_problem(path).goal
    fixed = text.replace(f"y = {g.y!r}", f"y = {table['goal']['y']!r}").replace(f"x = {g.x!r}",
                                                                                  f"x = {table['goal']['x']!r}")
    assert fixed != text
    path.write_text(fixed)
    code, stdout = run(capsys, "check", path)
    assert "goal: on the contacts" in stdout


@pytest.mark.slow
def test_simulate_project_goal_reaches_the_goal_that_is_otherwise_out_of_reach(tmp_path: Path,
                                                                              capsys: pytest.CaptureFixture[str]):
    """The off-contact goal is not reached (exit 3); with --project-goal the run says how far the goal moved and
    reaches it (exit 0)."""
    path = _off_goal_file(tmp_path)
    code, _ = run(capsys, "simulate", path, "--max-steps", "600")
    assert code == 3
    code, stdout = run(capsys, "simulate", path, "--project-goal", "--max-steps", "600")
    assert code == 0, stdout[-800:]
    assert "the goal moved onto the contacts by 0.021" in stdout


@pytest.mark.slow
def test_the_task_picture_says_which_stop_condition_ended_each_step(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                                    monkeypatch: pytest.MonkeyPatch):
    """The task picture does not claim the goal was reached (its steps stop on contacts, short of the last goal):
    its title says the steps ended by their stop conditions and its caption names each step's."""
    from synth.analysis.task import run_task
    from synth.io.task_file import load_task
    from synth.report import plot

    seen: dict[str, str] = {}
    real = plot.draw_simulation

    def spy(*args, **kw):
        fig = real(*args, **kw)
        seen["title"], seen["caption"] = fig.axes[0].get_title(), plot.caption_of(fig)
        return fig

    monkeypatch.setattr(plot, "draw_simulation", spy)
    code, _ = run(capsys, "task", TASK, "--out", tmp_path / "out")
    assert code == 0
    assert "reached the goal" not in seen["title"] and "stop condition" in seen["title"]
    res = run_task(load_task(TASK), "qp")
    for s in res.steps:
        assert f"[{s.index}] {s.name}: {s.stop}" in seen["caption"].replace("\n", " ")
