"""Tests of the problem-file loader and validator (synth/problem_file.py).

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

ROOT = Path(__file__).resolve().parent.parent
BAD = ROOT / "tests" / "bad_problems"
PROBLEMS = ROOT / "problems"

# stem -> (field, regex of the reason). The field is matched literally; None: no field (file-level).
BAD_CASES: dict[str, tuple[str | None, str]] = {
    "unknown-top-level-field": ("friction", r"unknown field; valid fields here are command, contacts, damping"),
    "unknown-contact-field": ("contacts[0].fixed_vertex",
                              r"unknown field; valid fields here are fixed, fixed_edge, mobile_vertex, mu, type"),
    "unknown-start-field": ("start.theta", r"unknown field; valid fields here are phi, x, y"),
    "missing-mu": ("mu", r"is missing \(required\)"),
    "start-missing-x": ("start.x", r"is missing \(required\)"),
    "missing-goal": ("goal", r"is missing \(required\)"),
    "mu-wrong-type": ("mu", r"must be a number, got str 'high'"),
    "mobile-clockwise": ("mobile.vertices", r"the vertices are clockwise; list them counter-clockwise"),
    "fixed-bow-tie": ("fixed[0].vertices", r"edges 0 and 2 intersect \(the polygon is self-intersecting\)"),
    "repeated-vertex": ("mobile.vertices", r"vertices 1 and 2 coincide \(zero-length edge 1\)"),
    "mobile-too-few-vertices": ("mobile.vertices", r"must be a list of at least 3 \[x, y\] pairs"),
    "fixed-not-array-of-tables": ("fixed", r"must be one or more \[\[fixed\]\] tables"),
    "mobile-overlaps-fixed": ("start", r"the mobile polygon overlaps fixed\[0\] at the start \(edge \d of the "
                              r"mobile polygon crosses edge 2 of fixed\[0\]\); move the start"),
    "mobile-flush-inside-fixed": ("start", r"the mobile polygon overlaps fixed\[0\] at the start"),
    "goal-overlaps-fixed": ("goal", r"the mobile polygon overlaps fixed\[0\] at the goal \(edge \d of the "
                            r"mobile polygon crosses edge 2 of fixed\[0\]\); move the goal"),
    "mu-negative": ("mu", r"= -0\.1 must be >= 0"),
    "mu-nan": ("mu", r"= nan must be finite"),
    "rho-zero": ("rho", r"= 0\.0 must be > 0"),
    "damping-not-symmetric": ("damping", r"= \[\[1\.0, 0\.5, 0\.0\], .*\] is not symmetric; "
                              r"B must be symmetric positive definite"),
    "damping-not-positive-definite": ("damping", r"= \[\[1\.0, 2\.0, 0\.0\], .*\] is not positive definite "
                                      r"\(eigenvalues \[-1\.0, 1\.0, 3\.0\]\)"),
    "damping-zero": ("damping", r"= 0\.0 must be > 0"),
    "damping-wrong-shape": ("damping", r"must be a number b \(B = b I\) or a 3x3 list of numbers"),
    "contact-fixed-edge-out-of-range": ("contacts[0].fixed_edge", r"= 7, but fixed\[0\] has 4 edges \(valid: 0\.\.3\)"),
    "contact-fixed-out-of-range": ("contacts[0].fixed", r"= 1, but there is 1 \[\[fixed\]\] polygon \(valid: 0\)"),
    "contact-index-not-integer": ("contacts[0].mobile_vertex", r"must be an integer index, got float 1\.0"),
    "contact-gap-too-large": ("contacts[0]", r"\(B: mobile vertex 0 / fixed\[0\] edge 2\) has gap 0\.05 at the start; "
                              r"a listed contact must hold there"),
    "contact-outside-edge": ("contacts[1]", r"\(B: mobile vertex 1 / fixed\[0\] edge 2\): the contact point "
                             r"\(0\.5, 0\) lies on the line of fixed\[0\] edge 2 but outside the edge "
                             r"\(edge parameter -0\.05769"),
    "contact-repeated": ("contacts[1]", r"repeats contacts\[0\] \(B: mobile vertex 0 / fixed\[0\] edge 2\)"),
    "contact-type-c": ("contacts[0].type", r"= 'C'; valid: \"A\" \(mobile edge against fixed vertex\) or \"B\""),
    "command-speed-zero": ("command.speed", r"= 0\.0 must be > 0"),
    "command-push-negative": ("command.push", r"= -0\.5 must be > 0"),
    "command-beta-wrong-length": ("command.beta", r"must be a list of two positive numbers"),
    "uncertainty-mu-reversed": ("uncertainty.mu", r"= \[0\.4, 0\.2\] is reversed; write \[lo, hi\] with lo <= hi"),
    "uncertainty-mu-excludes-nominal": ("uncertainty.mu", r"= \[0\.4, 0\.6\] excludes the nominal mu = 0\.3"),
    "uncertainty-mu-excludes-contact-mu": ("uncertainty.mu", r"= \[0\.2, 0\.4\] excludes contacts\[0\]\.mu = 0\.6"),
    "uncertainty-normal-angle-too-large": ("uncertainty.normal_angle", r"= 2\.0 rad must be below pi/2"),
    "invalid-toml-syntax": (None, r"is not valid TOML: .*line 4"),
}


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
def test_cli_check_reports_bad_file_without_traceback(stem: str) -> None:
    """`python -m synth check FILE` exits 1 with one `error: FILE: FIELD: reason` line on stderr."""
    path = BAD / f"{stem}.toml"
    out = subprocess.run([sys.executable, "-m", "synth", "check", str(path)], capture_output=True, text=True,
                         cwd=ROOT, timeout=60)
    assert out.returncode == 1
    assert "Traceback" not in out.stderr + out.stdout
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert re.search(_pattern(stem), lines[0])
    assert "0 of 1 problem files valid" in out.stdout


def test_cli_check_counts_valid_and_invalid_files(capsys: pytest.CaptureFixture[str]) -> None:
    """`synth check` with one good and two bad files reports each bad file and exits 1."""
    files = [str(PROBLEMS / "box-on-table.toml"), str(BAD / "mu-nan.toml"), str(BAD / "rho-zero.toml")]
    assert main(["check", *files]) == 1
    cap = capsys.readouterr()
    assert "1 of 3 problem files valid" in cap.out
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
