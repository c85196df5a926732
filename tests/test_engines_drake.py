"""synth on Drake (synth.engines.drake): the model against first principles (the damping law with a full B,
Coulomb sliding), then the open-loop check against synth's predictions, so that an agreement is not MuJoCo's
artefact."""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake", reason="Drake is an optional extra: pip install 'synth[drake]'")

from synth import load_problem, make_problem  # noqa: E402
from synth.engines import EngineError  # noqa: E402
from synth.engines.convex import convex_pieces, piece_of_edge  # noqa: E402
from synth.engines.crosscheck import crosscheck  # noqa: E402
from synth.engines.drake import DrakePlant, corners, geometry_friction  # noqa: E402
from synth.engines.world import world_of  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


def box_data(mu: float = 0.3, damping: object = 1.0) -> dict:
    """The box on the table as a dict (to vary it)."""
    with open(PROBLEMS / "box-on-table.toml", "rb") as fh:
        data = tomllib.load(fh)
    data["mu"] = mu
    data["damping"] = damping
    return data


def test_free_motion_settles_at_the_commanded_velocity_with_a_full_damping_matrix() -> None:
    """Away from contacts v -> v_c, also with off-diagonal damping (the explicit part of the controller)."""
    data = box_data(damping=[[2.0, 0.3, 0.1], [0.3, 1.5, -0.2], [0.1, -0.2, 0.8]])
    data["start"]["y"] = 2.0
    del data["contacts"]
    p = make_problem(data)
    plant = DrakePlant(world_of(p))
    v_c = np.array([0.3, 0.2, -0.4])
    plant.reset(p.start)
    plant.set_command(v_c)
    tau = plant.world.settings.mass / float(np.linalg.eigvalsh(p.damping)[0])
    plant.step(int(30 * tau / plant.timestep))
    assert np.allclose(plant.velocity(), v_c, rtol=1e-6, atol=1e-9)
    assert plant.contact_count() == 0


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_a_pushed_box_slides_at_the_coulomb_velocity(mu: float) -> None:
    """v_c = (u, -w, 0), B = b I, box flat on the table (two corner contacts): it slides at u - mu w."""
    p = make_problem(box_data(mu=mu))
    plant = DrakePlant(world_of(p))
    u, w = 1.0, 0.5
    plant.reset(p.start)
    plant.set_command(np.array([u, -w, 0.0]))
    T = plant.world.settings.time_scale
    plant.step(int(0.01 * T / plant.timestep))
    x0, t0 = plant.pose().x, plant.time
    plant.step(int(0.04 * T / plant.timestep))
    vx = (plant.pose().x - x0) / (plant.time - t0)
    assert vx == pytest.approx(u - mu * w, rel=2e-3)
    assert abs(plant.pose().phi) < 1e-3 and abs(plant.pose().y - 0.25) < 1e-3


def test_corners_are_small_triangles_at_the_convex_vertices() -> None:
    """A corner geometry at every convex vertex, none at the reflex ones, inside the polygon near its vertex."""
    v = load_problem(PROBLEMS / "ladder-against-wall.toml").fixed[0].vertices
    c = corners(v, 3.0)
    assert sorted(c) == [0, 1, 2, 4, 5]                          # vertex 3 is the reflex corner of the L
    for k, tri in c.items():
        assert np.allclose(tri[0], v[k]) and np.max(np.linalg.norm(tri - v[k], axis=1)) <= 0.01 * 3.0 + 1e-12


def test_friction_per_geometry_and_its_conflicts() -> None:
    """The peg's two contacts set the friction of their four geometries; the table piece under both corners of the
    box cannot have mu 0.3 for one and 0.5 for the other: an EngineError."""
    peg = load_problem(PROBLEMS / "peg-in-hole-two-contacts.toml")
    f = geometry_friction(world_of(peg))
    wall = piece_of_edge(convex_pieces(peg.fixed[0].vertices), 5, peg.fixed[0].n)   # the left wall's piece
    assert f[("mobile-corner", 0, 0)] == 0.2 and f[("fixed-piece", 0, wall)] == 0.2
    assert f[("fixed-corner", 0, 3)] == 0.35 and f[("mobile-piece", 0, 0)] == 0.35
    p = make_problem(box_data())
    one = world_of(p.with_contacts(p.contacts[:1]))
    conflicting = (p.contacts[0], replace(p.contacts[1], mu=0.5))
    with pytest.raises(EngineError, match="share the geometry fixed-piece"):
        geometry_friction(replace(one, contacts=conflicting))


@pytest.mark.parametrize("name", ["box-on-table", "box-tipping-over-table-edge", "peg-at-chamfer",
                                  "peg-in-hole-two-contacts", "plank-on-fulcrum"])
def test_open_loop_agrees_with_synths_prediction(name: str) -> None:
    """Drake's mean velocity over the first 5 % of the motion agrees with synth's prediction (0.5 deg, 2 %, modes)."""
    o = crosscheck(load_problem(PROBLEMS / f"{name}.toml"), "closed-form", engine="drake").open_loop
    assert o.status == "unique" and o.agree, (o.angle_deg, o.speed_ratio, o.modes_engine, o.modes_predicted)


def test_drake_also_takes_the_sliding_branch_of_the_wedging_peg() -> None:
    """The ambiguous wedging command: Drake slides too (the branch the rigid model admits beside the jam)."""
    o = crosscheck(load_problem(PROBLEMS / "peg-in-hole-wedging-mu1.toml"), "closed-form", engine="drake").open_loop
    assert o.status == "ambiguous" and o.agree and o.modes_engine == ["slide+", "slide-"]
