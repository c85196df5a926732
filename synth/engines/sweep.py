"""``synth sweep ... --plant mujoco``: the Monte Carlo sweep's plants also run in an engine.

Every sample of :func:`synth.analysis.sweep.sweep` draws one perturbed world (:mod:`synth.analysis.plant`: the same
perturbation sets, the same seeds). With ``plant=engine_plant("mujoco")`` (or ``"drake"``) each method runs twice
in that world: on synth's rigid model (the rows of method ``closed-form``, ``qp``) and in the engine model of the same
perturbed polygons, friction and start (rows of method ``closed-form@mujoco``, ``qp@mujoco``, with
``plant = "mujoco"``), with the same controller (commands from the nominal model at the measured pose), goal
tolerance and success rules. The success tables of the two plants then stand side by side (:func:`side_by_side`).

Engine rows have ``min_normal_force`` NaN (the engine's contact forces are not synth's ``lam_n``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from synth.analysis.task import Task  # internal
from synth.engines.runs import make_plant, run_problem, run_task, task_world
from synth.engines.world import world_of
from synth.errors import SynthError
from synth.model.problem import Problem

#: The plants a sweep accepts: synth's rigid model, and the engines.
PLANTS = ("rigid", "mujoco", "drake")


def check_plant(plant: str) -> str:
    """``plant`` if it is one of :data:`PLANTS` and installed; :class:`synth.InputError` for another name,
    :class:`synth.engines.EngineUnavailable` when the engine is not installed."""
    from synth.checks import check_choice
    from synth.engines import require

    check_choice(plant, PLANTS, "plant")
    if plant != "rigid":
        require(plant)
    return plant


def engine_method(method: str, plant: str) -> str:
    """The method label of an engine row: ``"closed-form@mujoco"``."""
    return f"{method}@{plant}"


@dataclass(frozen=True)
class EnginePlant:
    """An engine as the sweep's second plant (:class:`synth.analysis.records.SecondPlant`); picklable."""

    name: str

    def labels(self, methods: tuple[str, ...]) -> tuple[str, ...]:
        """The engine rows' method labels (``"qp@mujoco"``)."""
        return tuple(engine_method(m, self.name) for m in methods)

    def rows(self, source: Problem | Task, plant: Problem | Task, goal_offsets: tuple[float, ...],
             methods: tuple[str, ...], row0: dict[str, Any], dt: float | None,
             goal_slack: float) -> list[dict[str, Any]]:
        """:func:`engine_rows` in this engine."""
        return engine_rows(source, plant, goal_offsets, methods, self.name, row0, dt, goal_slack)


def engine_plant(plant: str) -> EnginePlant | None:
    """The ``plant=`` of :func:`synth.analysis.sweep.sweep` for a plant's name: None for ``"rigid"`` (synth's model
    only), an :class:`EnginePlant` for an installed engine (errors of :func:`check_plant`)."""
    check_plant(plant)
    return None if plant == "rigid" else EnginePlant(plant)


def engine_rows(source: Problem | Task, plant_world: Problem | Task, goal_offsets: tuple[float, ...],
                methods: tuple[str, ...], engine: str, row0: dict[str, Any], dt: float | None,
                goal_slack: float) -> list[dict[str, Any]]:
    """The engine rows of one sample: each method in ``engine``'s model of the sample's perturbed world.

    ``source`` is the controller's model, ``plant_world`` the drawn plant (a problem or a task, its start the
    perturbed start), ``goal_offsets`` its model-plant goal offsets, ``row0`` the sample's columns, ``goal_slack``
    the sweep's factor on the goal offsets (:data:`synth.analysis.sweep.GOAL_SLACK`).
    """
    rows = []
    for m in methods:
        row = dict(row0, method=engine_method(m, engine), plant=engine)
        u = (source.base if isinstance(source, Task) else source).uncertainty if m == "qp" else None
        try:
            if isinstance(source, Task):
                assert isinstance(plant_world, Task)
                plant = make_plant(engine, task_world(plant_world), source.name)
                tr = run_task(plant, source, m, world=plant_world, start=plant_world.start, uncertainty=u, dt=dt,
                              goal_slack=[goal_slack * d for d in goal_offsets])
                runs = tr.runs
                row.update({"success": int(tr.success), "reason": tr.reason, "message": tr.failed_message,
                            "steps_done": sum(1 for s in tr.steps if s.success),
                            "control_steps": sum(r.control_steps for r in runs),
                            "final_error": runs[-1].final_error if runs else math.nan,
                            "min_normal_force": math.nan,
                            "max_penetration": max((r.max_penetration for r in runs), default=0.0),
                            "engine_steps": sum(r.engine_steps for r in runs),
                            "wall_time": sum(r.wall_time for r in runs)})
            else:
                assert isinstance(plant_world, Problem)
                plant = make_plant(engine, world_of(plant_world), source.name)
                run = run_problem(plant, source, m, world=plant_world, start=plant_world.start, dt=dt,
                                  goal_tol=1e-3 * source.size + goal_slack * goal_offsets[0], uncertainty=u)
                row.update({"success": int(run.reached_goal), "reason": run.reason,
                            "message": "" if run.reached_goal else run.message, "steps_done": int(run.reached_goal),
                            "control_steps": run.control_steps, "final_error": run.final_error,
                            "min_normal_force": math.nan, "max_penetration": run.max_penetration,
                            "engine_steps": run.engine_steps, "wall_time": run.wall_time})
        except SynthError as exc:
            row.update({"success": 0, "reason": "engine-error", "message": str(exc)})
        rows.append(row)
    return rows


def side_by_side(summary: dict[str, Any], engine: str) -> str:
    """The success rates of the rigid model and of ``engine`` per method and scale, side by side (from
    :meth:`synth.analysis.sweep.SweepResult.summary`)."""
    ms = summary["methods"]
    lines = [f"  success rate per plant (Wilson 95%): rigid model | {engine}",
             f"  {'method':<12} {'scale':>6} {'n':>5}  {'rigid':>7} {'':<16} {engine:>7} {'':<16}"]
    for m in [k for k in ms if "@" not in k]:
        e = ms.get(engine_method(m, engine))
        if e is None:
            continue
        r = ms[m]
        for name in [*r["by_scale"], "all"]:
            a = r["overall"] if name == "all" else r["by_scale"][name]
            b = e["overall"] if name == "all" else e["by_scale"][name]
            if not a["n"]:
                continue
            lines.append(f"  {m:<12} {name:>6} {a['n']:>5}  {a['rate']:>7.3f} [{a['wilson95'][0]:.3f}, "
                         f"{a['wilson95'][1]:.3f}] {b['rate']:>7.3f} [{b['wilson95'][0]:.3f}, {b['wilson95'][1]:.3f}]")
    return "\n".join(lines)
