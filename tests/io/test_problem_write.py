"""Problems built in code and written back: Problem.build takes arrays, Polygons and Poses with the file's
defaults, and write_problem writes a TOML that loads to the same problem, for every problems/ file."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from synth import Polygon, Pose, Problem, ProblemFileError, load_problem, write_problem

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))


def same(a: Problem, b: Problem) -> None:
    """Every field of the two problems is equal (path and name aside)."""
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):
        d.pop("path")
        d.pop("name")
    assert da == db


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_write_problem_round_trips_every_problem_file(path: Path, tmp_path: Path):
    """Load -> write_problem -> load gives the same problem (bit for bit), and the file is plain TOML."""
    p = load_problem(path)
    out = write_problem(p, tmp_path / path.name)
    tomllib.loads(out.read_text(encoding="utf-8"))
    q = load_problem(out)
    same(p, q)
    assert q.name == p.name


def test_build_takes_arrays_polygons_and_poses_with_the_file_defaults():
    """Problem.build from numpy vertex arrays, a Polygon and Poses equals the file it was read from, with the
    contacts detected at the start, B = I and the default command when left out."""
    p = load_problem(ROOT / "problems" / "corner-on-table-tilted.toml")
    built = Problem.build(mobile=np.array(p.mobile.vertices), fixed=[Polygon(p.fixed[0].vertices)],
                          start=Pose(p.start.x, p.start.y, p.start.phi), goal=p.goal, mu=p.mu)
    assert [c.label() for c in built.contacts] == [c.label() for c in p.contacts] and built.contacts_detected
    assert np.array_equal(built.damping, np.eye(3))
    assert built.command.to_dict() == Problem.build(mobile=p.mobile, fixed=p.fixed[0], start=p.start, goal=p.goal,
                                                    mu=p.mu, command={}).command.to_dict()
    full = Problem.build(mobile=p.mobile, fixed=list(p.fixed), start=(p.start.x, p.start.y, p.start.phi),
                         goal={"x": p.goal.x, "y": p.goal.y, "phi": p.goal.phi}, mu=p.mu, contacts=list(p.contacts),
                         damping=p.damping, command=p.command, uncertainty=p.uncertainty, rho=p.rho)
    assert full.to_dict()["contacts"] == p.to_dict()["contacts"]
    assert np.array_equal(full.damping, p.damping) and full.rho == p.rho


def test_build_rejects_bad_input_naming_the_field():
    """A bad argument raises ProblemFileError (a ValueError) that names Problem.build and the field."""
    p = load_problem(ROOT / "problems" / "corner-on-table-tilted.toml")
    with pytest.raises(ProblemFileError, match=r"Problem\.build.*mu") as e:
        Problem.build(mobile=p.mobile, fixed=p.fixed[0], start=p.start, goal=p.goal, mu=-0.1)
    assert isinstance(e.value, ValueError)


def test_write_problem_keeps_units_and_uncertainty(tmp_path: Path):
    """A problem with [units], a non-isotropic B and [uncertainty] loads back with all three."""
    p = load_problem(ROOT / "problems" / "corner-slow-slide-uncertain.toml")
    q = Problem.build(mobile=p.mobile, fixed=list(p.fixed), start=p.start, goal=p.goal, mu=p.mu,
                      contacts=list(p.contacts), damping={"translational": 2.0, "rotational": 0.05},
                      uncertainty=p.uncertainty, units={"length": "mm", "force": "N"})
    r = load_problem(write_problem(q, tmp_path / "u.toml"))
    same(q, r)
    assert r.units.of("length") == "mm" and r.uncertainty == p.uncertainty
