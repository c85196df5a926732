"""Fine-motion tasks: an ordered sequence of contact situations executed end to end.

A task file (``docs/task-format.md``) is a problem file without ``goal`` and ``contacts`` at the
top level, plus an ordered ``[[steps]]`` array. Each step has its goal, its declared contacts (or
``"none"`` for a free motion), its ``[command]`` and the event that ends it (``until``). A step
starts where the previous one ended; its declared contacts must be exactly the contacts detected
there. :func:`run_task` executes the steps with :func:`synth.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from synth.analysis.simulation import SimulationResult, simulate
from synth.checks import check_choice
from synth.errors import SynthError
from synth.geometry.detect import detect_contacts
from synth.model.problem import ContactSpec, Pose, Problem, Uncertainty
from synth.model.task import Task, TaskStep

#: What ends a step successfully, per ``until``: the simulator's stop reason.
SUCCESS_REASON = {"goal": "goal", "contact": "contact", "lost": "lost-contact"}






@dataclass
class StepResult:
    """Outcome of one step: success, why, and the simulation (None when the step's contacts did
    not match at its start)."""

    index: int
    name: str
    success: bool
    reason: str
    message: str
    start: Pose
    final_pose: Pose
    simulation: SimulationResult | None
    detected: tuple[str, ...]

    until: str = "goal"

    @property
    def stop(self) -> str:
        """In words, the stop condition that ended the step and whether it was the one the step waited for."""
        wanted = STOP_WORDS.get(SUCCESS_REASON.get(self.until, ""), self.until)
        got = STOP_WORDS.get(self.reason, self.reason)
        return f"{got} (until = {self.until!r}: {'as planned' if self.success else 'expected ' + wanted})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (``docs/output-format.md``)."""
        sim = None if self.simulation is None else self.simulation.to_dict()
        return {"index": self.index, "name": self.name, "until": self.until, "success": self.success,
                "reason": self.reason, "stop": self.stop, "message": self.message, "start": self.start.to_dict(),
                "final_pose": self.final_pose.to_dict(), "detected_at_start": list(self.detected),
                "simulation": sim}


#: The simulator's stop reasons in words (the task picture and summaries say which ended each step).
STOP_WORDS = {"goal": "reached its goal", "contact": "stopped on a new contact",
              "lost-contact": "stopped when a declared contact was lost", "jammed": "jammed",
              "step-limit": "hit the step limit", "no-solution": "no quasi-static motion",
              "ill-posed": "no command", "wrong-contacts": "the contacts at its start were not the declared ones"}


@dataclass
class TaskResult:
    """Outcome of :func:`run_task`."""

    task: Task
    method: str
    steps: list[StepResult] = field(default_factory=list)

    @property
    def success(self) -> bool:
        """Whether every step succeeded."""
        return len(self.steps) == len(self.task.steps) and all(s.success for s in self.steps)

    @property
    def failed_step(self) -> StepResult | None:
        """The first failed step, if any."""
        return next((s for s in self.steps if not s.success), None)

    @property
    def final_pose(self) -> Pose:
        """Where the last executed step ended."""
        return self.steps[-1].final_pose if self.steps else self.task.start

    @property
    def reason(self) -> str:
        """``"success"`` or ``"<step name>: <reason>"`` of the first failed step."""
        f = self.failed_step
        return "success" if f is None else f"{f.name}: {f.reason}"

    @property
    def control_steps(self) -> int:
        """Total number of control steps over all executed steps."""
        return sum(len(s.simulation.steps) for s in self.steps if s.simulation is not None)

    @property
    def max_penetration(self) -> float:
        """Largest penetration over the run [length]."""
        return max((s.simulation.max_penetration for s in self.steps if s.simulation is not None), default=0.0)

    def trajectory(self) -> SimulationResult:
        """All steps' simulations concatenated (times continued), e.g. for :func:`synth.report.plot.draw_simulation`."""
        from dataclasses import replace as dc_replace

        out = []
        t0 = 0.0
        amb = 0
        for s in self.steps:
            sim = s.simulation
            if sim is None:
                continue
            out += [dc_replace(st, t=st.t + t0) for st in sim.steps]
            if sim.steps:
                t0 = out[-1].t
            amb += sim.ambiguous_steps
        last = self.task.step_problem(len(self.task.steps) - 1)
        return SimulationResult("goal" if self.success else self.reason, f"task {self.task.name}", out,
                                self.final_pose, 0.0, self.max_penetration, amb, self.method, self.task.size,
                                problem=last)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the body of ``synth task --json``, ``docs/output-format.md``)."""
        return {"task": self.task.name, "problem": self.task.path, "method": self.method, "success": self.success,
                "reason": self.reason, "control_steps": self.control_steps, "max_penetration": self.max_penetration,
                "max_penetration_relative": self.max_penetration / self.task.size,
                "steps": [s.to_dict() for s in self.steps]}

    def summary(self) -> str:
        """A few lines for a person: the outcome and, per step, the stop condition that ended it."""
        lines = [f"{self.task.name} ({self.method}): {'success' if self.success else 'FAILED at ' + self.reason}, "
                 f"{self.control_steps} control steps, max penetration {self.max_penetration:.3g}"]
        for st in self.steps:
            n = 0 if st.simulation is None else len(st.simulation.steps)
            lines.append(f"  [{st.index}] {st.name:<12} {'ok ' if st.success else 'FAIL'} {n:>4} steps: {st.stop}; "
                         f"contacts at start: {', '.join(st.detected) or 'none'}")
            if not st.success:
                lines.append(f"      {st.message}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"TaskResult({self.task.name!r}, {self.method!r}, {'success' if self.success else self.reason!r})"


def detected_at(world: Problem, pose: Pose) -> list[ContactSpec]:
    """Contacts detected at ``pose`` in ``world``, with the simulator's tolerance (``10 tol``)."""
    return detect_contacts(world.mobile, world.fixed, pose, 10 * world.tol, world.mu, world.rho)


def free_velocity(step: TaskStep, pose: Pose, rho: float) -> np.ndarray:
    """Constant velocity of a free-motion step: ``speed * unit(p_goal - p)`` in ``(x, y, q)``."""
    d = step.goal.generalized(rho) - pose.generalized(rho)
    n = float(np.linalg.norm(d))
    if n == 0.0:
        from synth.errors import IllPosedError

        raise IllPosedError(f"free-motion step {step.name!r} starts at its goal")
    return step.command.speed * d / n


def run_task(task: Task, method: str = "qp", *, plant: Task | None = None, start: Pose | None = None,
             uncertainty: Uncertainty | None = None, robust: bool = True, dt: float | None = None,
             solver: str | None = None, goal_tol: float | None = None, goal_slack: list[float] | None = None,
             ambiguity: str = "pessimistic", resynthesize: int = 1) -> TaskResult:
    """Execute the steps of ``task`` end to end with the simulator.

    Parameters
    ----------
    task : Task
        The controller's model.
    method : str
        ``"qp"`` (default, robust over the task's ``[uncertainty]``) or ``"closed-form"`` for the contact steps
        (free steps move at constant velocity).
    plant : Task, optional
        The true world (:meth:`Task.with_world`); default: ``task`` itself.
    start : Pose, optional
        Start of the first step (default: the plant's start).
    uncertainty : Uncertainty, optional
        Set for the robust QP; default: the task's ``[uncertainty]`` when ``robust``.
    robust : bool
        With ``method="qp"``, synthesize over the uncertainty set (default) rather than nominally.
    dt, solver, ambiguity :
        Passed to :func:`synth.simulate`.
    goal_tol : float, optional
        Goal tolerance of the ``until = "goal"`` steps (default ``1e-3 * size``).
    goal_slack : list of float, optional
        Per step, added to ``goal_tol`` (the unavoidable model-plant goal offset, see
        :func:`synth.analysis.plant.task_goal_offsets`).
    resynthesize : int
        The robust QP's hold policy (:class:`synth.commands.controller.Controller`), passed to
        :func:`synth.simulate`; 1 (default): a new robust QP at every control step.

    Each step starts where the previous one ended. The contacts detected there (in the plant)
    must be exactly the step's declared contacts, else the step fails with reason
    ``wrong-contacts``. Free steps move at ``speed * unit(goal - start)`` and stop at the first
    contact; contact steps run :func:`synth.simulate` (with ``stop_on_contact`` for
    ``until = "contact"``). A step succeeds when the simulator stops for the step's ``until``
    event (``goal``, ``contact``, ``lost-contact``). The run stops at the first failed step.
    """
    check_choice(method, ("closed-form", "qp"), "method")
    world_task = task if plant is None else plant
    if uncertainty is None and robust and method == "qp":
        uncertainty = task.uncertainty
    pose = world_task.start if start is None else start
    base_tol = 1e-3 * task.size if goal_tol is None else goal_tol
    result = TaskResult(task, method)
    for k, step in enumerate(task.steps):
        model = task.step_problem(k, pose)
        world = world_task.step_problem(k, pose)
        found = detected_at(world, pose)
        got = {c.key() for c in found}
        want = {c.key() for c in step.contacts}
        names = tuple(c.label() for c in found)
        if got != want:
            msg = (f"contacts at the start of step {step.name!r}: detected [{', '.join(names) or 'none'}], declared "
                   f"[{', '.join(c.label() for c in step.contacts) or 'none'}]")
            result.steps.append(StepResult(k, step.name, False, "wrong-contacts", msg, pose, pose, None, names,
                                           step.until))
            break
        tol_k = base_tol + (goal_slack[k] if goal_slack is not None else 0.0)
        try:
            if step.free:
                sim = simulate(model, "constant", v_c=free_velocity(step, pose, task.base.rho), dt=dt, goal_tol=tol_k,
                               plant=world, start=pose, stop_on_contact=True, ambiguity=ambiguity)
            else:
                sim = simulate(model, method, dt=dt, goal_tol=tol_k, solver=solver, plant=world, start=pose,
                               uncertainty=uncertainty if method == "qp" else None, nominal=uncertainty is None,
                               stop_on_contact=step.until == "contact", ambiguity=ambiguity,
                               resynthesize=resynthesize)
        except SynthError as exc:
            result.steps.append(StepResult(k, step.name, False, "ill-posed", str(exc), pose, pose, None, names,
                                           step.until))
            break
        ok = sim.reason == SUCCESS_REASON[step.until]
        result.steps.append(StepResult(k, step.name, ok, sim.reason, sim.message, pose, sim.final_pose, sim, names,
                                       step.until))
        pose = sim.final_pose
        if not ok:
            break
    return result
