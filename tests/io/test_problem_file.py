"""Tests of the problem-file loader and validator (synth/io/problem_file.py).

Each file in ``tests/bad_problems/`` is invalid for exactly one reason; the tests check that the
error names the file, the field and that reason, through the API and through ``synth check``.
The positive tests check defaults and values against closed forms computed here.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from synth import ContactSpec, ProblemFileError, load_problem, make_problem
from synth.cli import main

from ..bad_cases import BAD_CASES

ROOT = Path(__file__).resolve().parents[2]
BAD = ROOT / "tests" / "bad_problems"
PROBLEMS = ROOT / "problems"



def _pattern(stem: str) -> str:
    field, reason = BAD_CASES[stem]
    sep = " " if reason.startswith("= ") else ": "  # "field = value must ...", else "field: reason"
    where = f"{stem}.toml: " + (f"{field}{sep}" if field is not None else "")
    return re.escape(where) + reason


def _data(name: str) -> dict[str, Any]:
    with open(PROBLEMS / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


def test_every_bad_file_has_an_expected_error() -> None:
    """Each file in tests/bad_problems has an entry in BAD_CASES and vice versa."""
    assert {p.stem for p in BAD.glob("*.toml")} == set(BAD_CASES)


@pytest.mark.parametrize("stem", sorted(BAD_CASES))
def test_bad_file_raises_specific_error(stem: str) -> None:
    """load_problem rejects the file with a ProblemFileError naming the file, field and reason."""
    with pytest.raises(ProblemFileError, match=_pattern(stem)) as info:
        load_problem(BAD / f"{stem}.toml")
    field, _ = BAD_CASES[stem]
    assert info.value.field == (field or "")
    assert info.value.path.endswith(f"{stem}.toml")
    assert isinstance(info.value, ValueError)


@pytest.mark.slow
@pytest.mark.parametrize("stem", sorted(BAD_CASES))
def test_cli_check_reports_bad_file_without_traceback(stem: str, capsys: pytest.CaptureFixture[str]) -> None:
    """`synth check FILE` exits 1 with one `error: FILE: FIELD: reason` line on stderr (in process; the same
    through a subprocess, with a time limit, in tests/test_bad_inputs.py)."""
    path = BAD / f"{stem}.toml"
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr()
    assert "Traceback" not in out.err + out.out
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert re.search(_pattern(stem), lines[0])
    assert "0 of 1 files valid" in out.out


def test_cli_check_counts_valid_and_invalid_files(capsys: pytest.CaptureFixture[str]) -> None:
    """`synth check` with one good and two bad files reports each bad file and exits 1."""
    files = [str(PROBLEMS / "box-on-table.toml"), str(BAD / "mu-nan.toml"), str(BAD / "rho-zero.toml")]
    assert main(["check", *files]) == 1
    cap = capsys.readouterr()
    assert "1 of 3 files valid" in cap.out
    assert [ln.split(": ")[1] for ln in cap.err.strip().splitlines()] == [files[1], files[2]]


def test_missing_file_is_a_problem_file_error() -> None:
    """A path that does not exist raises ProblemFileError('file not found'), not OSError."""
    with pytest.raises(ProblemFileError, match=r"no-such-file\.toml: file not found"):
        load_problem(BAD / "no-such-file.toml")


def test_non_table_top_level_is_rejected() -> None:
    """make_problem on something that is not a table names the type it got."""
    with pytest.raises(ProblemFileError, match=r"<data>: must be a table, got list"):
        make_problem([1, 2])  # type: ignore[arg-type]


# --- positive tests --------------------------------------------------------------------------


def test_rho_default_is_radius_of_gyration_of_centered_rectangle() -> None:
    """box-on-table: rho**2 = (w**2 + h**2) / 12 for the 1.0 x 0.5 box centred on {T}."""
    p = load_problem(PROBLEMS / "box-on-table.toml")
    assert p.rho_defaulted
    assert p.rho == pytest.approx(math.sqrt((1.0**2 + 0.5**2) / 12), rel=1e-14)


@pytest.mark.parametrize(("name", "w", "h", "offset"), [
    ("ladder-against-wall", 3.0, 0.1, (1.5, 0.0)),
    ("peg-in-hole-two-contacts", 1.0, 3.0, (0.0, 1.5)),
])
def test_rho_default_follows_parallel_axis_theorem(name: str, w: float, h: float, offset: tuple[float, float]) -> None:
    """For a w x h rectangle whose centroid is at `offset` in {T}: rho**2 = (w**2 + h**2)/12 + |offset|**2."""
    p = load_problem(PROBLEMS / f"{name}.toml")
    assert np.allclose(p.mobile.centroid, offset, atol=1e-14)
    assert p.rho == pytest.approx(math.sqrt((w * w + h * h) / 12 + offset[0] ** 2 + offset[1] ** 2), rel=1e-13)


def test_rho_default_of_pentagon_matches_triangle_fan() -> None:
    """pentagon-on-incline: rho**2 = sum over a triangle fan of area * (|a|^2+|b|^2+|c|^2+a.b+b.c+c.a)/6 / area."""
    p = load_problem(PROBLEMS / "pentagon-on-incline.toml")
    v = p.mobile.vertices
    area = inertia = 0.0
    for k in range(1, len(v) - 1):
        a, b, c = v[0], v[k], v[k + 1]
        t = 0.5 * float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        area += t
        inertia += t * float(a @ a + b @ b + c @ c + a @ b + b @ c + c @ a) / 6.0
    assert p.rho == pytest.approx(math.sqrt(inertia / area), rel=1e-13)


def test_rho_given_is_respected() -> None:
    """plank-on-fulcrum gives rho = 0.6, which is used instead of the radius of gyration (0.578)."""
    p = load_problem(PROBLEMS / "plank-on-fulcrum.toml")
    assert p.rho == 0.6 and not p.rho_defaulted
    assert p.mobile.radius_of_gyration == pytest.approx(math.sqrt(4.01 / 12), rel=1e-13)
    assert p.p1[2] == pytest.approx(0.6 * 0.2, rel=1e-15)


def _without_contacts(name: str) -> dict[str, Any]:
    data = _data(name)
    del data["contacts"]
    return data


def test_detection_finds_two_type_b_contacts_of_box_on_table() -> None:
    """Box on table with no [[contacts]]: its two lower corners on the table top are detected."""
    p = make_problem(_without_contacts("box-on-table"))
    assert p.contacts_detected
    assert p.contacts == (ContactSpec("B", 0, 0, 2, 0.3), ContactSpec("B", 1, 0, 2, 0.3))


def test_detection_finds_type_a_contact_of_plank_on_fulcrum() -> None:
    """Plank on a wedge apex with no [[contacts]]: one type-A contact, mobile edge 0 / fixed vertex 2."""
    p = make_problem(_without_contacts("plank-on-fulcrum"))
    assert p.contacts == (ContactSpec("A", 0, 0, 2, 0.3),)


def test_detection_finds_type_b_and_type_a_of_tilted_peg() -> None:
    """Tilted peg in a hole with no [[contacts]]: the wall contact (B) and the rim contact (A), all mu = 0.2."""
    p = make_problem(_without_contacts("peg-in-hole-two-contacts"))
    assert p.contacts == (ContactSpec("B", 0, 0, 5, 0.2), ContactSpec("A", 1, 0, 3, 0.2))


def test_detection_finds_nothing_when_the_box_is_lifted() -> None:
    """A box 0.01 above the table with no [[contacts]] is valid and has no contacts."""
    data = _without_contacts("box-on-table")
    data["start"]["y"] = 0.26
    p = make_problem(data)
    assert p.contacts == () and p.contacts_detected


def test_scalar_damping_is_b_times_identity() -> None:
    """A scalar damping = 2.0 gives B = 2 I, read-only; the default is I."""
    p = load_problem(PROBLEMS / "box-on-slope-30deg.toml")
    assert np.array_equal(p.damping, 2.0 * np.eye(3))
    assert p.isotropic_damping == 2.0
    assert not p.damping.flags.writeable
    data = _data("box-on-table")
    data.pop("damping", None)
    assert np.array_equal(make_problem(data).damping, np.eye(3))


def test_matrix_damping_is_read_exactly() -> None:
    """A 3x3 SPD damping list becomes that matrix; isotropic_damping is None."""
    p = load_problem(PROBLEMS / "box-tipping-over-table-edge.toml")
    assert np.array_equal(p.damping, [[2.0, 0.3, 0.1], [0.3, 1.5, -0.2], [0.1, -0.2, 0.8]])
    assert p.isotropic_damping is None


def test_per_contact_mu_overrides_the_default() -> None:
    """peg-in-hole: the rim contact has mu = 0.35, the wall contact inherits mu = 0.2."""
    p = load_problem(PROBLEMS / "peg-in-hole-two-contacts.toml")
    assert p.mu == 0.2
    assert [c.mu for c in p.contacts] == [0.2, 0.35]


def test_defaults_of_optional_fields() -> None:
    """Defaults: phi = 0, damping I, speed = push = 1, beta = (1, 1), no uncertainty, name = file stem."""
    data = _data("box-on-table")
    for key in ("damping", "command", "name"):
        data.pop(key, None)
    del data["start"]["phi"]
    p = make_problem(data, path="somewhere/my-box.toml")
    assert p.start.phi == 0.0
    assert (p.command.speed, p.command.push, p.command.beta) == (1.0, 1.0, (1.0, 1.0))
    assert p.uncertainty is None
    assert p.name == "my-box"
    assert p.tol == pytest.approx(1e-6 * math.hypot(1.0, 0.5), rel=1e-14)


def test_uncertainty_table_is_read() -> None:
    """peg-in-hole: mu interval, normal angle and position bound as written; beta = (1, 2)."""
    p = load_problem(PROBLEMS / "peg-in-hole-two-contacts.toml")
    assert p.uncertainty is not None
    assert (p.uncertainty.mu, p.uncertainty.normal_angle, p.uncertainty.position) == ((0.15, 0.4), 0.005, 0.001)
    assert p.command.beta == (1.0, 2.0)


def test_integer_coordinates_are_accepted_as_numbers() -> None:
    """TOML integers (x = 0, vertices of ints) are valid numbers and become floats."""
    data = _data("box-on-table")
    data["start"] = {"x": 0, "y": 0.25}
    data["fixed"] = [{"vertices": [[-5, -1], [5, -1], [5, 0], [-5, 0]]}]
    p = make_problem(data)
    assert p.start.x == 0.0 and isinstance(p.start.x, float)
    assert p.fixed[0].vertices.dtype == np.float64


def test_gap_within_tolerance_is_accepted_and_beyond_is_rejected() -> None:
    """A listed contact with |gap| = 0.5 tol is accepted; with 2 tol it is rejected."""
    data = _data("box-on-table")
    tol = 1e-6 * math.hypot(1.0, 0.5)
    data["start"]["y"] = 0.25 + 0.5 * tol
    make_problem(data)
    data["start"]["y"] = 0.25 + 2 * tol
    with pytest.raises(ProblemFileError, match=r"contacts\[0\]: .* has gap"):
        make_problem(data)


# ---------------------------------------------------------------- valid ranges, file reading


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    """A file starting with the UTF-8 byte-order mark loads to the same problem as without it."""
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + (PROBLEMS / "box-on-table.toml").read_bytes())
    p, q = load_problem(path), load_problem(PROBLEMS / "box-on-table.toml")
    assert (p.mu, p.rho, p.start, p.goal, p.contacts) == (q.mu, q.rho, q.start, q.goal, q.contacts)
    assert np.array_equal(p.mobile.vertices, q.mobile.vertices)


def test_deep_nesting_and_special_files_are_file_level_errors(tmp_path: Path) -> None:
    """Arrays nested 100,000 deep, a directory, a device and an oversized file give ProblemFileError (no field)."""
    deep = tmp_path / "deep.toml"
    deep.write_text("mu = " + "[" * 100_000 + "]" * 100_000 + "\n")
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (16 * 1024 * 1024 + 1))
    for path, reason in ((deep, "nested too deeply"), (tmp_path, "is not a regular file"),
                         (Path("/dev/null"), "is not a regular file"), (big, "is larger than 16 MB")):
        with pytest.raises(ProblemFileError) as info:
            load_problem(path)
        assert info.value.field == "" and reason in info.value.reason


def _scaled(s: float = 1.0, k: float = 1.0) -> dict[str, Any]:
    """box-on-table with every length multiplied by ``s`` and the damping by ``k``."""
    data = _data("box-on-table")
    for poly in [data["mobile"], *data["fixed"]]:
        poly["vertices"] = [[s * x, s * y] for x, y in poly["vertices"]]
    for key in ("start", "goal"):
        data[key] = {"x": s * data[key]["x"], "y": s * data[key]["y"]}
    data["command"] = {"speed": s, "push": 0.5 * s}
    data["damping"] = k
    return data


@pytest.mark.parametrize(("s", "k"), [(1e-6, 1.0), (1e6, 1.0), (1.0, 1e-9), (1.0, 1e9), (1e-6, 1e9), (1e6, 1e-9),
                                      (1e-29, 1e29), (1e29, 1e-29)])
def test_problems_scaled_within_the_promised_ranges_are_valid(s: float, k: float) -> None:
    """Scaling lengths (and speeds) by s and damping by k keeps the problem valid: rho, tol and the detected
    geometry scale with s, B with k."""
    p, q = make_problem(_scaled(s, k)), load_problem(PROBLEMS / "box-on-table.toml")
    assert p.rho == pytest.approx(s * q.rho, rel=1e-12) and p.tol == pytest.approx(s * q.tol, rel=1e-12)
    assert np.allclose(p.damping, k * np.eye(3), rtol=1e-15, atol=0)
    assert [c.key() for c in p.contacts] == [c.key() for c in q.contacts]


# (field path in the data, a value at (or next to) the bound, a value just beyond it, the error's field)
SIZE = math.hypot(1.0, 0.5)
BOUNDS = [
    (("mu",), 1e3, 1.001e3, "mu"),
    (("damping",), 1e30, 1.001e30, "damping"),
    (("damping",), 1e-30, 0.999e-30, "damping"),
    (("command", "speed"), 1e-30, 0.999e-30, "command.speed"),
    (("command", "push"), 1e30, 1.001e30, "command.push"),
    (("rho",), 1.0001 * SIZE / 1e3, 0.999 * SIZE / 1e3, "rho"),
    (("rho",), 0.9999 * SIZE * 1e3, 1.001 * SIZE * 1e3, "rho"),
    (("goal", "phi"), -318 * math.pi, -320 * math.pi, "goal.phi"),  # whole turns: the box stays on the table
    (("uncertainty", "position"), 0.9999e6 * SIZE, 1.001e6 * SIZE, "uncertainty.position"),
]


@pytest.mark.parametrize(("keys", "ok", "beyond", "field"), BOUNDS, ids=[f"{b[3]}={b[1]:g}" for b in BOUNDS])
def test_valid_ranges_admit_their_bounds_and_nothing_beyond(keys: tuple[str, ...], ok: float, beyond: float,
                                                            field: str) -> None:
    """A value at the documented bound loads; just beyond it the error names the field and says out of range."""
    def with_value(x: float) -> dict[str, Any]:
        data = _data("box-on-table")
        data.setdefault("uncertainty", {})
        table = data
        for key in keys[:-1]:
            table = table.setdefault(key, {})
        table[keys[-1]] = x
        return data

    make_problem(with_value(ok))
    with pytest.raises(ProblemFileError) as info:
        make_problem(with_value(beyond))
    assert info.value.field == field and "is out of range" in info.value.reason


def test_world_coordinates_are_bounded_relative_to_the_object_size() -> None:
    """A fixed vertex at 0.9999e6 size is valid, one at 1.001e6 size is not; the same after scaling everything by
    1e-20."""
    for s in (1.0, 1e-20):
        data = _scaled(s)
        data["fixed"].append({"vertices": [[0.0, 10 * s], [0.9999e6 * SIZE * s, 10 * s], [0.0, 11 * s]]})
        make_problem(data)
        data["fixed"][1]["vertices"][1][0] = 1.001e6 * SIZE * s
        with pytest.raises(ProblemFileError, match=r"fixed\[1\]\.vertices\[1\]\[0\] = .* is out of range"):
            make_problem(data)


def _star(n: int) -> list[list[float]]:
    rng = np.random.default_rng(5)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(1.0, 2.0, n)
    return np.column_stack((20 + r * np.cos(ang), 5 + r * np.sin(ang))).tolist()


@pytest.mark.slow
def test_a_10000_vertex_polygon_is_checked_and_10001_are_refused(tmp_path: Path) -> None:
    """`synth check` accepts box-on-table with a 10,000-vertex obstacle (a subprocess with a time limit: a hang
    guard; the time is in benchmarks/bench_check.py) and refuses 10,001 vertices naming the polygon."""
    data = _data("box-on-table")
    text = (PROBLEMS / "box-on-table.toml").read_text()
    for n, ok in ((10_000, True), (10_001, False)):
        path = tmp_path / f"star-{n}.toml"
        path.write_text(text.replace("[start]", f"[[fixed]]\nvertices = {_star(n)!r}\n\n[start]"))
        out = subprocess.run([sys.executable, "-m", "synth", "check", str(path)], capture_output=True, text=True,
                             cwd=ROOT, timeout=60)
        assert out.returncode == (0 if ok else 1), out.stderr
        if not ok:
            assert "fixed[1].vertices: has 10001 vertices, more than the 10000 allowed per polygon" in out.stderr
    data["fixed"].append({"vertices": _star(999)})
    data["mobile"]["vertices"] = (0.5 * np.array(_star(1001)) - [10.0, 2.5]).tolist()
    with pytest.raises(ProblemFileError, match=r"fixed: the mobile polygon's 1001 vertices and the fixed polygons' "
                                               r"1003 make 1004003 vertex pairs, more than the 1000000"):
        make_problem(data)
