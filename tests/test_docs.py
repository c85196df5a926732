"""The documentation's examples run: docs/*.md and README.md.

- ```python blocks of one file run in order in one namespace, from the repository root.
- In ```console blocks, every line starting with `$ synth` runs as `python -m synth ...` (globs
  expanded from the repository root) and must exit 0; the output lines shown under it (except
  `...`) must appear in its output.
- In ```text blocks, a `$ synth` line shows a failing command: it must exit non-zero, and the
  lines shown under it must appear in its standard output or error.
- ```toml blocks must parse; those that define a `[mobile]` polygon must be valid problems.
"""

from __future__ import annotations

import glob
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from synth import make_problem

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md")) + [p for p in [ROOT / "README.md"] if p.exists()]
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)


def _blocks(path: Path, lang: str) -> list[tuple[int, str]]:
    """(line number, body) of every fenced block of language `lang` in `path`."""
    text = path.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start()) + 1, m.group(2)) for m in FENCE.finditer(text) if m.group(1) == lang]


def _sessions(body: str) -> list[tuple[str, list[str]]]:
    """The `$ synth ...` commands of a block with the output lines shown under each."""
    out: list[tuple[str, list[str]]] = []
    current: tuple[str, list[str]] | None = None
    for line in body.splitlines():
        if line.startswith("$ "):
            current = (line[2:].strip(), [])
            out.append(current)
        elif current is not None and line.strip() not in ("", "..."):
            current[1].append(line.rstrip())
    return [(cmd, shown) for cmd, shown in out if cmd.startswith("synth ") or cmd == "synth"]


def _run(cmd: str) -> subprocess.CompletedProcess[str]:
    args: list[str] = []
    for a in shlex.split(cmd)[1:]:
        if any(ch in a for ch in "*?["):
            matches = sorted(glob.glob(a, root_dir=ROOT))
            assert matches, f"glob {a!r} matches nothing"
            args += matches
        else:
            args.append(a)
    return subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def _cases(lang: str) -> list[tuple[Path, int, str, list[str]]]:
    return [(p, line, cmd, shown) for p in DOCS for line, body in _blocks(p, lang) for cmd, shown in _sessions(body)]


CONSOLE = _cases("console")
TEXT = _cases("text")


def test_documentation_files_exist() -> None:
    """docs/ has the problem format, the conventions and the API reference."""
    assert {"problem-format.md", "conventions.md", "api.md"} <= {p.name for p in DOCS}


@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in DOCS if _blocks(p, "python")], ids=lambda p: p.name)
def test_python_blocks_run(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The file's python blocks run in sequence, in one namespace, from the repository root."""
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {"__name__": f"docs_{path.stem}"}
    for line, body in _blocks(path, "python"):
        exec(compile(body, f"{path.name}, block at line {line}", "exec"), namespace)


@pytest.mark.slow
@pytest.mark.parametrize(("path", "line", "cmd", "shown"), CONSOLE,
                         ids=[f"{c[0].name}:{c[1]}:{c[2]}" for c in CONSOLE])
def test_console_commands_succeed_and_show_real_output(path: Path, line: int, cmd: str, shown: list[str]) -> None:
    """A `$ synth ...` line of a console block exits 0 and prints the lines shown under it."""
    out = _run(cmd)
    assert out.returncode == 0, f"{path.name}:{line}: `{cmd}` exited {out.returncode}: {out.stderr}"
    printed = {ln.rstrip() for ln in out.stdout.splitlines()}
    missing = [s for s in shown if s not in printed]
    assert not missing, f"{path.name}:{line}: `{cmd}` does not print {missing}"


@pytest.mark.slow
@pytest.mark.parametrize(("path", "line", "cmd", "shown"), TEXT, ids=[f"{c[0].name}:{c[1]}:{c[2]}" for c in TEXT])
def test_failing_examples_fail_as_shown(path: Path, line: int, cmd: str, shown: list[str]) -> None:
    """A `$ synth ...` line of a text block exits non-zero and prints the lines shown under it."""
    out = _run(cmd)
    assert out.returncode != 0, f"{path.name}:{line}: `{cmd}` succeeded"
    assert "Traceback" not in out.stderr
    printed = {ln.rstrip() for ln in (out.stdout + out.stderr).splitlines()}
    missing = [s for s in shown if s not in printed]
    assert not missing, f"{path.name}:{line}: `{cmd}` does not print {missing}"


@pytest.mark.parametrize("path", [p for p in DOCS if _blocks(p, "toml")], ids=lambda p: p.name)
def test_toml_blocks_are_valid(path: Path) -> None:
    """Every toml block parses; every one with a [mobile] table is a valid problem (a valid task
    when it has [[steps]], docs/task-format.md)."""
    from synth.io.task_file import make_task

    for line, body in _blocks(path, "toml"):
        data = tomllib.loads(body)
        if "mobile" in data:
            (make_task if "steps" in data else make_problem)(data, path=f"{path.name}, block at line {line}")
