"""Closed-loop runs in an engine plant: synth re-plans the command every control period from the measured pose.

This is :func:`synth.simulate` with an engine as the plant. At every control period the pose is read from the
engine, the contacts there are detected in the plant's geometry, synth computes its command at that pose
from the controller's model (:func:`synth.closed_form_command` or :func:`synth.synthesize`), and the engine
runs the period under the damping controller with that command. Between control instants the engine is
stepped in chunks short enough (at most half the goal tolerance travelled per chunk) to stop at the goal and,
with ``stop_on_contact``, at the impact of a new contact, as :func:`synth.simulate` does (it shortens its step
to the impact); a lost contact is noticed at the next control instant, as in :func:`synth.simulate`.

Contacts in a compliant engine sit at a small penetration and chatter on the scale of the contact deformation
(``docs/engines.md``), so detection has a hysteresis: a contact is *made* when its gap is within the rigid
simulator's ``10 tol`` plus the current penetration depth, and a contact already made is *kept* while its gap is
within ``max(10 tol, ENGINE_CONTACT_TOL * size)`` plus the penetration depth.

Tasks (:func:`run_task`) run their steps one after the other in one engine model, without resetting it
between steps (the body keeps its velocity), with the rules of :func:`synth.analysis.task.run_task`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Collection
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

# synth's internal names used by the engines package (here and in sweep.py), for the lead's moves:
from synth.analysis.simulation import penetration_depth
from synth.analysis.task import SUCCESS_REASON, Task, free_velocity
from synth.commands.closed_form import closed_form_command
from synth.commands.synthesize import synthesize
from synth.engines.plant import Plant
from synth.engines.settings import EngineSettings, derive_settings, time_scale
from synth.engines.world import World, world_of
from synth.errors import IllPosedError, InfeasibleError, SolverError, SynthError
from synth.geometry.contact import contact_geometry
from synth.geometry.detect import detect_contacts
from synth.model.problem import ContactSpec, Pose, Problem, Uncertainty

Array = NDArray[np.float64]

#: Contact detection tolerance in an engine, as a fraction of size, on top of the current penetration depth.
ENGINE_CONTACT_TOL = 1e-4
#: A contact's identity, :meth:`synth.ContactSpec.key`: (type, mobile feature, fixed polygon, fixed feature).
Key = tuple[str, int, int, int]
#: A control period whose mean speed is below this fraction of the commanded speed counts as a jam.
JAM_SPEED = 1e-3


def contact_label(c: ContactSpec) -> str:
    """The name of a contact in results: ``B0/0.7`` (type, mobile feature, fixed polygon, fixed feature), the
    format of :class:`synth.analysis.simulation.Step`."""
    return f"{c.type}{c.mobile_index}/{c.fixed}.{c.fixed_index}"


@dataclass
class EngineRun:
    """Outcome of a closed-loop run in an engine (the fields of :class:`synth.SimulationResult` that apply).

    Attributes
    ----------
    reason : str
        ``goal``, ``contact`` (with ``stop_on_contact``), ``lost-contact``, ``jammed``, ``step-limit``, ``ill-posed``
        (synth had no command) or ``engine-error`` (the engine's state is not finite).
    message : str
    final_pose : Pose
    final_error : float
        ``|p - p2|`` in ``(x, y, q)`` at the end [length].
    max_penetration : float
        Deepest vertex of either polygon inside the other over the run (sampled at every control instant
        and at the end) [length].
    lost_contacts : tuple of str
        The desired contacts lost (``lost-contact``), by :func:`contact_label`.
    control_steps, engine_steps : int
    sim_time, wall_time : float
        Simulated [s] and wall-clock [s] time.
    path : list of (t, x, y, phi)
        The pose at every control instant and at the end.
    final_contacts : tuple of contact keys
        The contacts made at the end (:meth:`synth.ContactSpec.key`; the next task step's held contacts).
    """

    reason: str
    message: str
    final_pose: Pose
    final_error: float
    max_penetration: float
    lost_contacts: tuple[str, ...]
    control_steps: int
    engine_steps: int
    sim_time: float
    wall_time: float
    path: list[tuple[float, float, float, float]] = field(default_factory=list)
    final_contacts: tuple[Key, ...] = ()

    @property
    def reached_goal(self) -> bool:
        """Whether the run stopped at the goal."""
        return self.reason == "goal"

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (without the path)."""
        return {"reason": self.reason, "message": self.message, "reached_goal": self.reached_goal,
                "final_pose": [self.final_pose.x, self.final_pose.y, self.final_pose.phi],
                "final_error": self.final_error, "max_penetration": self.max_penetration,
                "lost_contacts": list(self.lost_contacts), "control_steps": self.control_steps,
                "engine_steps": self.engine_steps, "sim_time": self.sim_time, "wall_time": self.wall_time}


def make_plant(engine: str, world: World, label: str = "synth") -> Plant:
    """The plant of ``world`` in ``engine`` (``"mujoco"`` or ``"drake"``; :class:`synth.engines.EngineUnavailable`
    when it is not installed)."""
    from synth.engines import require

    plant: Plant = require(engine).plant(world, label)
    return plant


def command_at(model: Problem, method: str, pose: Pose, uncertainty: Uncertainty | None = None) -> Array:
    """The command synth computes for ``model`` at ``pose``: the closed form, or the QP (robust over
    ``uncertainty`` when given, else nominal, as :func:`synth.simulate` does)."""
    if method == "closed-form":
        return np.asarray(closed_form_command(model, pose=pose, predict=False).v_c, dtype=float)
    if uncertainty is None:
        return np.asarray(synthesize(model, pose=pose, nominal=True, predict=False).v_c, dtype=float)
    robust = replace(model, uncertainty=uncertainty)
    return np.asarray(synthesize(robust, pose=pose, predict=False).v_c, dtype=float)


def detection_tol(world: Problem, penetration: float, held: bool = True) -> float:
    """The engine's contact tolerance [length]: to keep a contact already made (``held``),
    ``max(10 tol, ENGINE_CONTACT_TOL * size) + penetration``; to make a new one, ``10 tol + penetration``."""
    return (max(10 * world.tol, ENGINE_CONTACT_TOL * world.size) if held else 10 * world.tol) + penetration


def detect(world: Problem, pose: Pose, held: Collection[Key] = (), penetration: float | None = None
           ) -> list[ContactSpec]:
    """The contacts at ``pose`` in ``world`` with the hysteresis of the module docstring: those in ``held`` (keys of
    contacts made before) within the keeping tolerance, the others within the making one (``penetration``: the
    depth at ``pose``, computed when not given)."""
    pen = penetration_depth(world, pose) if penetration is None else penetration
    found = detect_contacts(world.mobile, world.fixed, pose, detection_tol(world, pen), world.mu, world.rho)
    make = detection_tol(world, pen, held=False)
    out = []
    for c in found:
        if c.key() not in held:
            g = contact_geometry(world, c, pose)
            if not (abs(g.gap) <= make and g.inside_edge(make)):
                continue
        out.append(c)
    return out


def run_problem(plant: Plant, model: Problem, method: str = "closed-form", *, world: Problem | None = None,
                start: Pose | None = None, v_c: Array | None = None, goal_tol: float | None = None,
                dt: float | None = None, max_steps: int | None = None, uncertainty: Uncertainty | None = None,
                stop_on_contact: bool = False, reset: bool = True, held: Collection[Key] | None = None) -> EngineRun:
    """Run ``model``'s motion in ``plant`` under synth's closed-loop control (see the module docstring).

    Parameters
    ----------
    plant : Plant
        The engine model (of ``world``'s geometry).
    model : Problem
        The controller's model: commands are computed from it at the measured pose; its contacts are the
        desired ones and its goal the target.
    method : str
        ``"closed-form"``, ``"qp"`` or ``"constant"`` (then ``v_c`` is required).
    world : Problem, optional
        The plant's geometry (contacts detected, penetration measured); default ``model``.
    start : Pose, optional
        Where the body is put (with ``reset``); default the model's start.
    v_c : array (3,), optional
        The constant command of ``method="constant"`` [length/s].
    goal_tol, dt, max_steps, uncertainty, stop_on_contact :
        As in :func:`synth.simulate` (``dt`` the control period, default ``0.01 size / speed``).
    reset : bool
        Put the body at ``start`` at rest first (False: continue from the engine's current state).
    held : collection of contact keys, optional
        The contacts already made at the start (default: the model's contacts), for the detection's hysteresis.
    """
    t_wall = time.perf_counter()
    world = model if world is None else world
    rho, size = model.rho, model.size
    cmd = model.command
    dt = 0.01 * size / cmd.speed if dt is None else dt
    goal_tol = 1e-3 * size if goal_tol is None else goal_tol
    if reset:
        plant.reset(model.start if start is None else start)
    p2 = model.p2
    pose = plant.pose()
    p = pose.generalized(rho)
    dist0 = float(np.linalg.norm(p2 - p))
    max_steps = int(20 * dist0 / (cmd.speed * dt)) + 200 if max_steps is None else max_steps
    h = plant.timestep
    n_ctrl = max(1, int(round(dt / h)))
    desired = {c.key(): c for c in model.contacts}
    made: set[Key] = set(desired if held is None else held)
    # |v_o| <= sqrt(cond B) |v_c| (the damping controller's power balance), twice that for transients
    ev_b = np.linalg.eigvalsh(model.damping)
    speed_bound = 2.0 * math.sqrt(float(ev_b[-1] / ev_b[0]))
    t0 = plant.time
    max_pen = pen_here = penetration_depth(world, pose)
    path = [(0.0, pose.x, pose.y, pose.phi)]
    reason, message = "step-limit", f"stopped after {max_steps} control steps"
    lost: tuple[str, ...] = ()
    fine = stop_on_contact   # new contacts are watched for at every chunk
    engine_steps = 0
    i = 0

    def contacts_event(pose: Pose, pen: float) -> tuple[str, str, tuple[str, ...]] | None:
        found = {c.key(): c for c in detect(world, pose, made, pen)}
        made.clear()
        made.update(found)
        if stop_on_contact and set(found) - set(desired):
            names = ", ".join(sorted(contact_label(c) for k, c in found.items() if k not in desired))
            return "contact", f"new contact(s) {names} at control step {i}", ()
        gone = tuple(sorted(contact_label(c) for k, c in desired.items() if k not in found))
        if gone:
            return "lost-contact", f"desired contact(s) {', '.join(gone)} lost at control step {i}", gone
        return None

    def new_contact(pose: Pose) -> tuple[str, str, tuple[str, ...]] | None:
        # between control instants only a new contact is watched for (stop_on_contact), as synth.simulate stops a
        # step at the impact; a lost contact is noticed at the next control instant, as in synth.simulate
        found = detect(world, pose, made)
        new = sorted(contact_label(c) for c in found if c.key() not in desired)
        if not new:
            return None
        made.clear()
        made.update(c.key() for c in found)
        return ("contact", f"new contact(s) {', '.join(new)} at control step {i}", ())

    done = False
    for i in range(max_steps):  # noqa: B007 - i is read by contacts_event
        err = float(np.linalg.norm(p2 - p))
        if err <= goal_tol:
            reason, message = "goal", f"goal reached within {err:.3g} (tolerance {goal_tol:.3g})"
            break
        pen_here = penetration_depth(world, pose)
        max_pen = max(max_pen, pen_here)
        ev = contacts_event(pose, pen_here)
        if ev is not None:
            reason, message, lost = ev
            break
        try:
            u = np.asarray(v_c, dtype=float) if method == "constant" else command_at(model, method, pose,
                                                                                      uncertainty)
        except (IllPosedError, InfeasibleError, SolverError) as exc:
            reason, message = "ill-posed", f"no command at control step {i}: {exc}"
            break
        plant.set_command(u)
        speed_c = max(float(np.linalg.norm(u)), 1e-300) * speed_bound
        n_chk = max(1, min(n_ctrl, int(0.5 * goal_tol / (speed_c * h))))
        p_start = p
        left = n_ctrl
        while left > 0:
            k = n_chk if fine else max(n_chk, int((err - goal_tol) / (speed_c * h)))
            k = min(k, left)
            plant.step(k)
            engine_steps += k
            left -= k
            pose = plant.pose()
            p = pose.generalized(rho)
            if not np.all(np.isfinite(p)):
                reason, message, done = "engine-error", f"the engine's state is not finite at control step {i}", True
                break
            err = float(np.linalg.norm(p2 - p))
            if err <= goal_tol:
                break
            if fine and left > 0:
                ev = new_contact(pose)
                if ev is not None:
                    reason, message, lost = ev
                    done = True
                    break
        path.append((plant.time - t0, pose.x, pose.y, pose.phi))
        if done:
            break
        moved = float(np.linalg.norm(p - p_start))
        if err > goal_tol and moved <= JAM_SPEED * cmd.speed * (n_ctrl * h):
            reason, message = "jammed", f"the object does not move in control step {i} (moved {moved:.3g})"
            break
    else:
        i = max_steps
    final = plant.pose()
    pen_end = penetration_depth(world, final)
    max_pen = max(max_pen, pen_end)
    final_keys = tuple(c.key() for c in detect(world, final, made, pen_end))
    return EngineRun(reason, message, final, float(np.linalg.norm(p2 - final.generalized(rho))), max_pen, lost,
                     i + 1 if reason != "goal" else i, engine_steps, plant.time - t0, time.perf_counter() - t_wall,
                     path, final_keys)


def task_settings(task: Task) -> EngineSettings:
    """Engine settings for a whole task: the smallest time scale of its steps (each from the previous step's goal,
    or the task's start, to its own goal)."""
    rho = task.base.rho
    here = task.start.generalized(rho)
    Ts = []
    for s in task.steps:
        g = s.goal.generalized(rho)
        Ts.append(time_scale(float(np.linalg.norm(g - here)), s.command.speed, s.command.push, task.size))
        here = g
    return derive_settings(task.base.damping, task.size, min(Ts))


def task_world(task: Task) -> World:
    """The :class:`World` of a task: its polygons, with the friction of every step's declared contacts."""
    contacts = [c for s in task.steps for c in s.contacts]
    base = task.base
    return world_of(base, task_settings(task), contacts=contacts)


@dataclass
class EngineTaskStep:
    """One step of an engine task run."""

    index: int
    name: str
    success: bool
    reason: str
    message: str
    run: EngineRun | None
    detected: tuple[str, ...]


@dataclass
class EngineTaskRun:
    """Outcome of :func:`run_task`: the steps executed (the run stops at the first failed one)."""

    task: Task
    method: str
    steps: list[EngineTaskStep]

    @property
    def success(self) -> bool:
        """Whether every step succeeded."""
        return len(self.steps) == len(self.task.steps) and all(s.success for s in self.steps)

    @property
    def reason(self) -> str:
        """``"success"`` or ``"<step name>: <reason>"`` of the first failed step."""
        f = next((s for s in self.steps if not s.success), None)
        return "success" if f is None else f"{f.name}: {f.reason}"

    @property
    def failed_message(self) -> str:
        """The message of the first failed step (empty on success)."""
        f = next((s for s in self.steps if not s.success), None)
        return "" if f is None else f.message

    @property
    def runs(self) -> list[EngineRun]:
        """The engine runs of the executed steps."""
        return [s.run for s in self.steps if s.run is not None]


def run_task(plant: Plant, task: Task, method: str = "closed-form", *, world: Task | None = None,
             start: Pose | None = None, uncertainty: Uncertainty | None = None, dt: float | None = None,
             goal_slack: list[float] | None = None) -> EngineTaskRun:
    """The steps of ``task`` end to end in ``plant`` (the engine model of ``world``'s geometry, default ``task``).

    The rules of :func:`synth.analysis.task.run_task`: each step starts where the previous ended; the contacts
    detected there must be its declared ones (else ``wrong-contacts``); free steps move at constant velocity toward
    their goal until a contact appears; contact steps run :func:`run_problem` (``stop_on_contact`` for
    ``until = "contact"``); a step succeeds when the run stops for its ``until`` event. ``uncertainty``: the set of
    the robust QP (``method = "qp"``; None: nominal).
    """
    world_task = task if world is None else world
    pose = world_task.start if start is None else start
    plant.reset(pose)
    base_tol = 1e-3 * task.size
    out = EngineTaskRun(task, method, [])
    held: tuple[Key, ...] = ()          # the contacts made at the end of the previous step
    for k, step in enumerate(task.steps):
        model = task.step_problem(k, pose)
        here = world_task.step_problem(k, pose)
        found = detect(here, pose, held)
        names = tuple(contact_label(c) for c in found)
        if {c.key() for c in found} != {c.key() for c in step.contacts}:
            msg = (f"contacts at the start of step {step.name!r}: detected [{', '.join(names) or 'none'}], declared "
                   f"[{', '.join(contact_label(c) for c in step.contacts) or 'none'}]")
            out.steps.append(EngineTaskStep(k, step.name, False, "wrong-contacts", msg, None, names))
            break
        tol_k = base_tol + (goal_slack[k] if goal_slack is not None else 0.0)
        try:
            if step.free:
                run = run_problem(plant, model, "constant", world=here, v_c=free_velocity(step, pose, task.base.rho),
                                  dt=dt, goal_tol=tol_k, stop_on_contact=True, reset=False, held=held)
            else:
                run = run_problem(plant, model, method, world=here, dt=dt, goal_tol=tol_k,
                                  uncertainty=uncertainty if method == "qp" else None,
                                  stop_on_contact=step.until == "contact", reset=False, held=held)
        except SynthError as exc:
            out.steps.append(EngineTaskStep(k, step.name, False, "ill-posed", str(exc), None, names))
            break
        ok = run.reason == SUCCESS_REASON[step.until]
        out.steps.append(EngineTaskStep(k, step.name, ok, run.reason, run.message, run, names))
        pose = run.final_pose
        held = run.final_contacts
        if not ok:
            break
    return out


__all__ = ["ENGINE_CONTACT_TOL", "EngineRun", "EngineTaskRun", "EngineTaskStep", "command_at", "contact_label",
           "detect", "make_plant", "run_problem", "run_task", "task_settings", "task_world"]
