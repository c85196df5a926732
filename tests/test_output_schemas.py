"""One schema for every output: every subcommand's --json document on every problems/ file (and task file), the
trajectory files and report.json validate against synth/schemas/<output>.schema.json; every number in a schema
declares its unit, fixed units are in the key's name, and a key means the same unit everywhere."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from synth.cli import main
from synth.io.serialize import read_table, schema_names, schema_path
from tests.schema_check import validate

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))
TASKS = sorted((ROOT / "tasks").glob("*.toml"))
#: The fixed units and the suffix a key with that unit carries.
SUFFIX = {"s": "_s", "rad": "_rad", "rad/s": "_rad_s"}
#: The paper's symbols that look like a unit suffix: t_s is the pure-sliding direction of eq. 8, not a time.
PAPER_SYMBOLS = {"t_s"}
#: Every output of the command line (docs/output-format.md).
OUTPUTS = {"check", "geometry", "predict", "command", "margins", "simulate", "trajectory", "task", "sweep", "report"}


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, Any]:
    """``synth ARGV`` in this process: its exit status and its stdout parsed as one JSON document."""
    capsys.readouterr()
    code = main(list(argv))
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_every_output_has_a_schema():
    """synth/schemas/ holds one <output>.schema.json per output of docs/output-format.md, and nothing else."""
    assert set(schema_names()) == OUTPUTS


@pytest.mark.parametrize("name", [*sorted(OUTPUTS), "defs"])
def test_every_schema_is_a_valid_json_schema(name: str):
    """Each schema file is a valid Draft 2020-12 JSON Schema."""
    jsonschema.Draft202012Validator.check_schema(json.loads(schema_path(name).read_text()))


def _numbers(node: Any, key: str = "", path: str = "") -> list[tuple[str, str, Any]]:
    """``(key, path, schema)`` of every schema in ``node`` that describes a number or an array of numbers."""
    out: list[tuple[str, str, Any]] = []
    if isinstance(node, dict):
        t = node.get("type")
        types = set(t) if isinstance(t, list) else {t}
        items = node.get("items") if isinstance(node.get("items"), dict) else {}
        it = items.get("type")
        item_types = set(it) if isinstance(it, list) else {it}
        if "number" in types or ("array" in types and "number" in item_types) or "x-unit" in node:
            out.append((key, path, node))
        for k, v in node.items():
            if k == "properties":
                for name, sub in v.items():
                    out += _numbers(sub, name, f"{path}.{name}")
            elif k in ("items", "additionalProperties") and isinstance(v, dict) and "x-unit" not in node:
                out += _numbers(v, key, f"{path}[]")
            elif k in ("oneOf", "anyOf", "allOf"):
                for i, sub in enumerate(v):
                    out += _numbers(sub, key, f"{path}<{i}>")
            elif k == "$defs":
                for name, sub in v.items():
                    out += _numbers(sub, name, f"{path}#{name}")
    return out


def _all_numbers() -> list[tuple[str, str, str, Any]]:
    return [(name, k, p, s) for name in [*OUTPUTS, "defs"]
            for k, p, s in _numbers(json.loads(schema_path(name).read_text()))]


def test_every_number_declares_its_unit_and_fixed_units_are_in_the_key():
    """Every number (or array of numbers) in every schema has an x-unit; a key in seconds ends in _s, in radians in
    _rad, in rad/s in _rad_s, and a key with such a suffix has that unit."""
    bad = []
    for name, key, path, s in _all_numbers():
        unit = s.get("x-unit")
        if unit is None:
            bad.append(f"{name}{path}: no x-unit")
            continue
        if isinstance(unit, list) or key in PAPER_SYMBOLS:  # a documented mixed array, e.g. start_error (dx, dy, dphi)
            continue
        for u, suffix in SUFFIX.items():
            others = [x for x in SUFFIX.values() if x != suffix and x.endswith(suffix)]
            has = key.endswith(suffix) and not any(key.endswith(o) for o in others)
            if (unit == u) != has and key not in ("", "defs"):
                bad.append(f"{name}{path}: key {key!r} has unit {unit!r}")
    assert not bad, "\n".join(bad)


def test_a_key_has_one_unit_in_every_schema():
    """The same key means the same thing everywhere: a numeric key has the same unit in every schema."""
    units: dict[str, set[str]] = {}
    for _, key, _, s in _all_numbers():
        if key and isinstance(s.get("x-unit"), str):
            units.setdefault(key, set()).add(s["x-unit"])
    assert not {k: u for k, u in units.items() if len(u) > 1}


def _trajectory_files(files: dict[str, str]) -> None:
    """The trajectory file validates line by line (header, then steps)."""
    header, rows = read_table(files["trajectory"])
    validate("trajectory", header)
    assert rows, files["trajectory"]
    for r in rows:
        validate("trajectory", r)


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_every_subcommand_json_validates_on_every_problem_file(path: Path, capsys: pytest.CaptureFixture[str],
                                                              tmp_path: Path):
    """check, geometry, predict, command, margins, simulate (CSV and JSON-lines trajectories too) and sweep with
    --json on a problems/ file print one document each, valid against its schema."""
    f = str(path)
    for sub in ("check", "geometry"):
        code, doc = run_json(capsys, sub, f, "--json")
        assert code == 0 and doc["schema"] == sub
        validate(sub, doc)
    code, doc = run_json(capsys, "command", f, "--json")
    assert code in (0, 3)
    validate("command", doc)
    v_c = ",".join(repr(x) for x in doc["v_c"])
    code, pred = run_json(capsys, "predict", f, f"--velocity={v_c}", "--json")
    assert code in (0, 3)
    validate("predict", pred)
    assert pred["solutions"] == doc["predicted"]["solutions"]  # the same outcome, with the same keys, in both
    code, doc = run_json(capsys, "margins", f, "--json")
    assert code in (0, 3)
    validate("margins", doc)
    for fmt in ("csv", "jsonl"):
        code, doc = run_json(capsys, "simulate", f, "--json", "--out", str(tmp_path / fmt), "--format", fmt,
                             "--max-steps", "400")
        assert code in (0, 3)
        validate("simulate", doc)
        _trajectory_files(doc["files"])
    code, doc = run_json(capsys, "sweep", f, "--json", "--samples", "2", "--workers", "1", "--scales", "1")
    assert code == 0
    validate("sweep", doc)


@pytest.mark.slow
@pytest.mark.parametrize("path", TASKS, ids=[p.stem for p in TASKS])
def test_task_check_and_sweep_json_validate_on_every_task_file(path: Path, capsys: pytest.CaptureFixture[str],
                                                               tmp_path: Path):
    """Task (and its trajectory CSV), check and sweep with --json on a tasks/ file validate against their schemas."""
    code, doc = run_json(capsys, "task", str(path), "--json", "--out", str(tmp_path))
    assert code in (0, 3)
    validate("task", doc)
    _trajectory_files(doc["files"])
    code, doc = run_json(capsys, "check", str(path), "--json")
    assert code == 0 and doc["files"][0]["kind"] == "task"
    validate("check", doc)
    code, doc = run_json(capsys, "sweep", str(path), "--json", "--samples", "1", "--workers", "1", "--scales", "1")
    validate("sweep", doc)


@pytest.mark.slow
def test_compare_json_and_report_json_validate_over_every_problem_file(capsys: pytest.CaptureFixture[str],
                                                                      tmp_path: Path):
    """Compare --json over problems/ (and a file that does not load) prints the report document, which is
    DIR/report.json with the files it wrote, valid against report.schema.json."""
    files = [str(p) for p in PROBLEMS] + [str(ROOT / "tests" / "bad_problems" / "mu-negative.toml")]
    code, doc = run_json(capsys, "compare", *files, "--out", str(tmp_path), "--json", "--quiet")
    assert code == 1  # the bad file
    validate("report", doc)
    saved = json.loads((tmp_path / "report.json").read_text())
    validate("report", saved)
    assert {k: v for k, v in doc.items() if k != "files"} == saved
    assert set(doc["files"]) == {"html", "markdown", "json"}
    for p in saved["problems"][:-1]:
        assert set(p["commands"]) == {"closed-form", "qp", "max-margin", "paper-literal"}
