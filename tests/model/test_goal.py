"""The goal against the listed contacts: its distance from their C-faces / C-edge, and the goal moved onto them,
checked by the distance of the contact features at the goal pose (plane geometry, independent of the C-face code)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from synth import Pose, load_problem
from synth.model.problem import ContactSpec, Problem

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))


def feature_distance(problem: Problem, spec: ContactSpec, pose: Pose) -> float:
    """The distance between the contact's two features at ``pose``: a mobile vertex to the line of a fixed edge
    (type B) or a fixed vertex to the line of a mobile edge (type A), from the polygons' vertices alone."""
    world = problem.mobile.transformed(pose.x, pose.y, pose.phi)
    fixed = problem.fixed[spec.fixed].vertices
    if spec.type == "B":
        p = world[spec.mobile_index]
        a, b = fixed[spec.fixed_index], fixed[(spec.fixed_index + 1) % len(fixed)]
    else:
        p = fixed[spec.fixed_index]
        a, b = world[spec.mobile_index], world[(spec.mobile_index + 1) % len(world)]
    d = b - a
    return abs(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])) / math.hypot(*d)


def moved_off(problem: Problem, dx: float, dy: float) -> Problem:
    g = problem.goal
    return replace(problem, goal=Pose(g.x + dx, g.y + dy, g.phi))


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_every_problem_goal_is_on_its_contacts(path: Path):
    """Each problems/ file's goal is on its contacts, and moving it onto them leaves it where it is."""
    p = load_problem(path)
    gc = p.goal_check()
    assert gc.on_contacts, gc
    assert all(feature_distance(p, c, p.goal) < 1e-6 * p.size for c in p.contacts)
    assert p.with_goal_on_contacts() is p


@pytest.mark.parametrize("name", ["corner-on-table-tilted", "plank-on-fulcrum"])
def test_a_goal_moved_off_the_contact_is_reported_and_moved_back_onto_it(name: str):
    """One contact (type B and type A): a goal moved 0.021 off is reported with the features' distance at the goal
    as its distance, and the moved goal, at the same orientation and that distance away, has the features in
    touch again."""
    p = load_problem(ROOT / "problems" / f"{name}.toml")
    assert len(p.contacts) == 1
    off = moved_off(p, 0.0, 0.021)
    d = feature_distance(off, off.contacts[0], off.goal)
    assert d > 0.01
    gc = off.goal_check()
    assert not gc.on_contacts
    assert abs(gc.gaps[0]) == pytest.approx(d, rel=1e-9) and gc.distance == pytest.approx(d, rel=1e-9)
    back = off.with_goal_on_contacts()
    assert back.goal.phi == off.goal.phi
    assert feature_distance(back, back.contacts[0], back.goal) < 1e-12
    assert math.hypot(back.goal.x - off.goal.x, back.goal.y - off.goal.y) == pytest.approx(d, rel=1e-9)
    assert back.goal_check().on_contacts


def test_a_goal_off_a_two_contact_edge_moves_to_the_point_where_both_contacts_touch():
    """Two contacts: the moved goal puts both contacts' features in touch at the goal's orientation."""
    p = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    assert len(p.contacts) == 2
    off = moved_off(p, 0.013, -0.008)
    assert not off.goal_check().on_contacts
    back = off.with_goal_on_contacts()
    assert back.goal.phi == off.goal.phi
    for c in back.contacts:
        assert feature_distance(back, c, back.goal) < 1e-9
    assert back.goal_check().on_contacts
