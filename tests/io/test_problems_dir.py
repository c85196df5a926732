"""The example problems in problems/: each is valid and physically consistent, and together they
cover the contact situations synth handles (types A and B, one and two contacts, A-A, A-B, B-B, ...).

The contact checks recompute gaps and edge positions from the polygons directly (point-to-line
distances in {W}), independently of synth.geometry.contact.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from synth import Pose, Problem, contact_geometries, detect_contacts, load_problem
from synth.model.overlap import penetration

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "problems").glob("*.toml"))
IDS = [f.stem for f in FILES]
NO_HEADER = {"box-on-table"}  # the package's first example, written before the header-comment convention


@pytest.fixture(scope="module")
def problems() -> dict[str, Problem]:
    return {f.stem: load_problem(f) for f in FILES}


def _world(problem: Problem, pose: Pose) -> np.ndarray:
    c, s = math.cos(pose.phi), math.sin(pose.phi)
    v = problem.mobile.vertices
    return np.column_stack((pose.x + c * v[:, 0] - s * v[:, 1], pose.y + s * v[:, 0] + c * v[:, 1]))


def _point_on_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(signed distance of p to the line ab, positive on the right of a->b; position along ab in 0..1)."""
    d = b - a
    L = math.hypot(d[0], d[1])
    return float(d[1] * (p - a)[0] - d[0] * (p - a)[1]) / L, float((p - a) @ d) / (L * L)


def _contact_distances(problem: Problem, pose: Pose) -> list[tuple[float, float]]:
    """For each contact: (distance of its vertex from its edge's line, position along the edge)."""
    w = _world(problem, pose)
    out = []
    for c in problem.contacts:
        fv = problem.fixed[c.fixed].vertices
        if c.type == "B":  # mobile vertex on fixed edge; the right side of a CCW edge is outside
            a, b = fv[c.fixed_index], fv[(c.fixed_index + 1) % len(fv)]
            out.append(_point_on_segment(w[c.mobile_index], a, b))
        else:  # fixed vertex on mobile edge
            a, b = w[c.mobile_index], w[(c.mobile_index + 1) % len(w)]
            out.append(_point_on_segment(fv[c.fixed_index], a, b))
    return out


def test_there_are_at_least_ten_problems() -> None:
    """problems/ holds at least ten example problems."""
    assert len(FILES) >= 10


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_problem_loads_with_contacts_command_and_comment(path: Path, problems: dict[str, Problem]) -> None:
    """Each file loads, has a contact, a [command] table, and starts with a comment saying what it is."""
    p = problems[path.stem]
    assert len(p.contacts) >= 1
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# ") or path.stem in NO_HEADER
    assert "command" in tomllib.loads(text)
    assert p.name == path.stem


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_contacts_hold_at_start_and_goal(path: Path, problems: dict[str, Problem]) -> None:
    """Every contact touches (|gap| <= 1e-9 size) inside its edge at the start and at the goal."""
    p = problems[path.stem]
    for pose in (p.start, p.goal):
        for dist, t in _contact_distances(p, pose):
            assert abs(dist) <= 1e-9 * p.size
            assert 0.0 < t < 1.0


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_polygons_do_not_overlap_at_start_and_goal(path: Path, problems: dict[str, Problem]) -> None:
    """The mobile polygon only touches the fixed ones at the start and at the goal."""
    p = problems[path.stem]
    for pose in (p.start, p.goal):
        w = _world(p, pose)
        for f in p.fixed:
            assert penetration(w, f.vertices, p.tol) is None


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_listed_contacts_are_all_the_contacts(path: Path, problems: dict[str, Problem]) -> None:
    """Detection at the start finds exactly the listed contacts (none is forgotten)."""
    p = problems[path.stem]
    found = detect_contacts(p.mobile, p.fixed, p.start, p.tol, p.mu, p.rho)
    assert {c.key() for c in found} == {c.key() for c in p.contacts}


def _pair(p: Problem) -> str:
    return "-".join(sorted(c.type for c in p.contacts))


def test_problems_cover_the_contact_situations(problems: dict[str, Problem]) -> None:
    """Together the problems cover A, B, A-A, A-B, B-B, one and two contacts, and detection."""
    ps = problems.values()
    pairs = {_pair(p) for p in ps}
    assert {"A", "B", "A-A", "A-B", "B-B"} <= pairs
    assert any(p.contacts_detected for p in ps)
    assert sum(not p.contacts_detected for p in ps) >= len(problems) - 2


def test_problems_cover_geometry_and_parameters(problems: dict[str, Problem]) -> None:
    """Coverage: phi != 0, {T} off the centroid, tilted normals, given rho, SPD damping, uncertainty, per-contact mu."""
    ps = list(problems.values())
    assert any(p.start.phi != 0 for p in ps)
    assert any(float(np.linalg.norm(p.mobile.centroid)) > 0.1 * p.size for p in ps)
    tilted = [p for p in ps if any(min(abs(n) for n in g.n) > 0.1 for g in contact_geometries(p))]
    assert len(tilted) >= 2
    assert any(not p.rho_defaulted for p in ps)
    assert any(p.isotropic_damping is None and np.count_nonzero(p.damping - np.diag(np.diag(p.damping))) for p in ps)
    assert sum(p.uncertainty is not None for p in ps) >= 3
    assert any(p.uncertainty is not None and p.uncertainty.mu and p.uncertainty.normal_angle
               and p.uncertainty.position for p in ps)
    assert any(len({c.mu for c in p.contacts}) > 1 for p in ps)
    chamfer = [p for p in ps if "chamfer" in p.name]
    assert chamfer and len(chamfer[0].contacts) == 1


def test_rotated_peg_matches_unrotated_peg(problems: dict[str, Problem]) -> None:
    """Rotating the peg-in-hole scene by 20 deg leaves every frame-independent quantity unchanged."""
    a, b = problems["peg-in-hole-two-contacts"], problems["peg-in-hole-rotated-20deg"]
    assert b.start.phi - a.start.phi == pytest.approx(math.radians(20), abs=1e-15)
    for ga, gb in zip(contact_geometries(a), contact_geometries(b), strict=True):
        c, s = math.cos(math.radians(20)), math.sin(math.radians(20))
        assert gb.n == pytest.approx([c * ga.n[0] - s * ga.n[1], s * ga.n[0] + c * ga.n[1]], abs=1e-14)
        assert (gb.n_q, gb.v_q, gb.edge_param) == pytest.approx((ga.n_q, ga.v_q, ga.edge_param), abs=1e-12)


def test_synth_check_accepts_every_problem() -> None:
    """`python -m synth check problems/*.toml` exits 0 and reports every file valid."""
    out = subprocess.run([sys.executable, "-m", "synth", "check", *map(str, FILES)], capture_output=True,
                         text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert f"{len(FILES)} of {len(FILES)} files valid" in out.stdout
    assert out.stderr == ""
