"""Fine-motion tasks: an ordered sequence of contact situations executed end to end.

A task file (``docs/task-format.md``) is a problem file without ``goal`` and ``contacts`` at the
top level, plus an ordered ``[[steps]]`` array. Each step has its goal, its declared contacts (or
``"none"`` for a free motion), its ``[command]`` and the event that ends it (``until``). A step
starts where the previous one ended; its declared contacts must be exactly the contacts detected
there. :func:`run_task` executes the steps with :func:`synth.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from synth.analysis.simulation import SimulationResult, simulate
from synth.checks import check_choice
from synth.errors import ProblemFileError, SynthError
from synth.geometry.contact import contact_geometry
from synth.geometry.detect import detect_contacts
from synth.io.problem_file import COMMAND_KEYS, FieldReader, make_problem, read_command, read_contact, read_toml
from synth.model.polygon import Polygon
from synth.model.problem import CommandSpec, ContactSpec, Pose, Problem, Uncertainty

Until = Literal["goal", "contact", "lost"]

TASK_TOP_KEYS = {"name", "mu", "rho", "damping", "mobile", "fixed", "start", "command", "uncertainty", "steps"}
STEP_KEYS = {"name", "goal", "contacts", "command", "until"}
UNTIL = ("goal", "contact", "lost")

#: What ends a step successfully, per ``until``: the simulator's stop reason.
SUCCESS_REASON = {"goal": "goal", "contact": "contact", "lost": "lost-contact"}


@dataclass(frozen=True)
class TaskStep:
    """One step: its goal, declared contacts (empty: free motion), command and ending event.

    ``until``: ``"goal"`` (reach the goal keeping the contacts), ``"contact"`` (a new contact
    appears), ``"lost"`` (a declared contact is lost, e.g. a corner sliding off a chamfer's end).
    """

    name: str
    goal: Pose
    contacts: tuple[ContactSpec, ...]
    command: CommandSpec
    until: Until

    @property
    def free(self) -> bool:
        """Whether this is a free motion (no declared contacts)."""
        return not self.contacts


@dataclass(frozen=True)
class Task:
    """A validated task: the world (``base``: polygons, friction, damping, start, uncertainty) and
    its steps. Build it with :func:`load_task` or :func:`make_task`."""

    base: Problem
    steps: tuple[TaskStep, ...]

    @property
    def name(self) -> str:
        """The task's name."""
        return self.base.name

    @property
    def path(self) -> str:
        """The file it came from."""
        return self.base.path

    @property
    def start(self) -> Pose:
        """The start pose of the first step."""
        return self.base.start

    @property
    def size(self) -> float:
        """The mobile polygon's diameter [length]."""
        return self.base.size

    @property
    def tol(self) -> float:
        """``1e-6 * size`` [length]."""
        return self.base.tol

    @property
    def mu(self) -> float:
        """Default friction coefficient."""
        return self.base.mu

    @property
    def uncertainty(self) -> Uncertainty | None:
        """The task's uncertainty set."""
        return self.base.uncertainty

    def step_problem(self, k: int, start: Pose | None = None) -> Problem:
        """Step ``k`` as a :class:`Problem` starting at ``start`` (default: the task start); not
        re-validated (its contacts are checked when the step starts, see :func:`run_task`)."""
        s = self.steps[k]
        return replace(self.base, start=self.start if start is None else start, goal=s.goal, contacts=s.contacts,
                       contacts_detected=False, command=s.command, name=f"{self.name}: {s.name}")

    def with_world(self, mobile: Polygon, fixed: tuple[Polygon, ...], mu: float | None, start: Pose) -> Task:
        """The same steps in another world (a plant): other polygons, friction of every contact
        ``mu`` (None: unchanged) and start."""
        base = replace(self.base, mobile=mobile, fixed=fixed, start=start, uncertainty=None,
                       name=f"{self.name} (plant)")
        steps = self.steps
        if mu is not None:
            base = replace(base, mu=mu)
            steps = tuple(replace(s, contacts=tuple(replace(c, mu=mu) for c in s.contacts)) for s in steps)
        return Task(base, steps)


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

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary."""
        sim = None if self.simulation is None else self.simulation.summary()
        return {"index": self.index, "name": self.name, "success": self.success, "reason": self.reason,
                "message": self.message, "start": [self.start.x, self.start.y, self.start.phi],
                "final_pose": [self.final_pose.x, self.final_pose.y, self.final_pose.phi],
                "detected_at_start": list(self.detected), "simulation": sim}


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
        return SimulationResult("goal" if self.success else self.reason, f"task {self.task.name}", out,
                                self.final_pose, 0.0,
                                self.max_penetration, amb, self.method, self.task.size)

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"task": self.task.name, "method": self.method, "success": self.success, "reason": self.reason,
                "control_steps": self.control_steps, "max_penetration": self.max_penetration,
                "max_penetration_relative": self.max_penetration / self.task.size,
                "steps": [s.summary() for s in self.steps]}


def _prefixed(path: str, prefix: str, fn: Any, *args: Any) -> Any:
    """Call ``fn(*args)`` and prefix the field of its ProblemFileError with ``prefix``."""
    try:
        return fn(*args)
    except ProblemFileError as err:
        if err.path != path:
            raise
        raise ProblemFileError(path, f"{prefix}.{err.field}" if err.field else prefix, err.reason) from None


def load_task(path: str | Path) -> Task:
    """Read and validate a task file (``docs/task-format.md``).

    Raises
    ------
    ProblemFileError
        With the file, the field (``steps[2].contacts[0].fixed_edge``) and the reason.
    """
    return make_task(read_toml(path), path=str(path))


def is_task_data(data: dict[str, Any]) -> bool:
    """Whether parsed TOML is a task (it has ``steps``) rather than a problem."""
    return isinstance(data, dict) and "steps" in data


def make_task(data: dict[str, Any], path: str = "<data>") -> Task:
    """Validate task data (the parsed TOML as a dict) and build a :class:`Task`."""
    rd = FieldReader(path)
    if not isinstance(data, dict):
        raise rd.fail("", "must be a table")
    for key, what in (("goal", "goal"), ("contacts", "contacts")):
        if key in data:
            raise rd.fail(key, f"a task has no top-level {what}: each [[steps]] table has its own "
                          f"(steps[k].{what})")
    rd.table(data, "", TASK_TOP_KEYS)
    raw_steps = rd.required(data, "steps", "")
    if not isinstance(raw_steps, list) or not raw_steps or not all(isinstance(s, dict) for s in raw_steps):
        raise rd.fail("steps", "must be one or more [[steps]] tables, each with a goal and contacts")
    head = {k: v for k, v in data.items() if k != "steps"}
    head["goal"] = head.get("start", {})
    base = make_problem(head, path=path)
    rd.size = base.size  # the steps' goals are bounded like the start (docs/problem-format.md, "Valid ranges")
    default_cmd = base.command
    steps: list[TaskStep] = []
    for k, raw in enumerate(raw_steps):
        steps.append(_step(rd, raw, k, base, default_cmd))
    # first step: its contacts must be exactly those at the start
    first = steps[0]
    found = detect_contacts(base.mobile, base.fixed, base.start, 10 * base.tol, base.mu, base.rho)
    want = {c.key() for c in first.contacts}
    got = {c.key() for c in found}
    if want != got:
        names = ", ".join(c.describe() for c in found) or "none"
        raise rd.fail("steps[0].contacts", f"must be the contacts at the start, which are: {names}")
    for i, c in enumerate(first.contacts):
        g = contact_geometry(base, c)
        if abs(g.gap) > base.tol or not g.inside_edge(base.tol):
            raise rd.fail(f"steps[0].contacts[{i}]", f"({c.describe()}) does not hold at the start "
                          f"(gap {g.gap:.6g}, edge parameter {g.edge_param:.6g})")
    u = base.uncertainty
    if u is not None and u.mu is not None:
        lo, hi = u.mu
        for k, s in enumerate(steps):
            for i, c in enumerate(s.contacts):
                if not lo <= c.mu <= hi:
                    raise rd.fail("uncertainty.mu", f"= [{lo}, {hi}] excludes steps[{k}].contacts[{i}].mu = {c.mu}; "
                                  "the interval must contain every contact's nominal mu")
    return Task(replace(base, contacts=(), contacts_detected=False), tuple(steps))


def _step(rd: FieldReader, raw: dict[str, Any], k: int, base: Problem, default_cmd: CommandSpec) -> TaskStep:
    f = f"steps[{k}]"
    rd.table(raw, f, STEP_KEYS)
    name = raw.get("name", f"step {k}")
    if not isinstance(name, str):
        raise rd.fail(f"{f}.name", f"must be a string, got {name!r}")
    goal = rd.pose(rd.required(raw, "goal", f), f"{f}.goal")
    rc = rd.required(raw, "contacts", f)
    contacts: tuple[ContactSpec, ...]
    if isinstance(rc, str):
        if rc != "none":
            raise rd.fail(f"{f}.contacts", f"= {rc!r}; write contacts = \"none\" for a free motion, or one or two "
                          "[[steps.contacts]] tables")
        contacts = ()
    elif isinstance(rc, list):
        if not rc:
            raise rd.fail(f"{f}.contacts", "is empty; write contacts = \"none\" for a free motion")
        if len(rc) > 2:
            raise rd.fail(f"{f}.contacts", f"has {len(rc)} contacts; a step maintains one or two")
        contacts = tuple(_prefixed(rd.path, f, read_contact, rd, c, i, base.mu, base.mobile, list(base.fixed))
                         for i, c in enumerate(rc))
        if len(contacts) == 2 and contacts[0].key() == contacts[1].key():
            raise rd.fail(f"{f}.contacts[1]", f"repeats contacts[0] ({contacts[0].describe()}); list each basic "
                          "contact once")
    else:
        raise rd.fail(f"{f}.contacts", f"must be \"none\" or [[steps.contacts]] tables, got {rc!r}")
    until = raw.get("until", "goal")
    if until not in UNTIL:
        raise rd.fail(f"{f}.until", f"= {until!r}; valid: \"goal\" (reach the goal), \"contact\" (stop at the first "
                      "new contact) or \"lost\" (stop when a declared contact is lost)")
    if until == "lost" and not contacts:
        raise rd.fail(f"{f}.until", "= \"lost\" needs declared contacts; a free motion has none to lose")
    if "command" in raw:
        ct = rd.table(raw["command"], f"{f}.command", COMMAND_KEYS)
        if not contacts:
            extra = sorted(set(ct) - {"speed"})
            if extra:
                raise rd.fail(f"{f}.command.{extra[0]}", "a free-motion step moves at constant velocity toward its "
                              "goal; only speed applies")
        merged = {"speed": default_cmd.speed, "push": default_cmd.push, "beta": list(default_cmd.beta), **ct}
        cmd = _prefixed(rd.path, f, read_command, rd, merged)
    else:
        cmd = default_cmd
    if contacts:
        for i, c in enumerate(contacts):
            g = contact_geometry(base, c, goal)
            if abs(g.gap) > base.tol:
                raise rd.fail(f"{f}.goal", f"contacts[{i}] ({c.describe()}) has gap {g.gap:.6g} at the step's goal; "
                              f"the goal of a contact step must lie on its contacts' C-faces (|gap| <= {base.tol:.3g})")
            if until == "goal" and not g.inside_edge(base.tol):
                raise rd.fail(f"{f}.goal", f"contacts[{i}] ({c.describe()}) lies outside its edge at the step's goal "
                              f"(edge parameter {g.edge_param:.6g}); a step that ends at its goal must keep it")
    return TaskStep(name, goal, contacts, cmd, until)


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


def run_task(task: Task, method: str = "closed-form", *, plant: Task | None = None, start: Pose | None = None,
             uncertainty: Uncertainty | None = None, robust: bool = True, dt: float | None = None,
             solver: str | None = None, goal_tol: float | None = None, goal_slack: list[float] | None = None,
             ambiguity: str = "pessimistic") -> TaskResult:
    """Execute the steps of ``task`` end to end with the simulator.

    Parameters
    ----------
    task : Task
        The controller's model.
    method : str
        ``"closed-form"`` or ``"qp"`` for the contact steps (free steps move at constant velocity).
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
            result.steps.append(StepResult(k, step.name, False, "wrong-contacts", msg, pose, pose, None, names))
            break
        tol_k = base_tol + (goal_slack[k] if goal_slack is not None else 0.0)
        try:
            if step.free:
                sim = simulate(model, "constant", v_c=free_velocity(step, pose, task.base.rho), dt=dt, goal_tol=tol_k,
                               plant=world, start=pose, stop_on_contact=True, ambiguity=ambiguity)
            else:
                sim = simulate(model, method, dt=dt, goal_tol=tol_k, solver=solver, plant=world, start=pose,
                               uncertainty=uncertainty if method == "qp" else None,
                               stop_on_contact=step.until == "contact", ambiguity=ambiguity)
        except SynthError as exc:
            result.steps.append(StepResult(k, step.name, False, "ill-posed", str(exc), pose, pose, None, names))
            break
        ok = sim.reason == SUCCESS_REASON[step.until]
        result.steps.append(StepResult(k, step.name, ok, sim.reason, sim.message, pose, sim.final_pose, sim, names))
        pose = sim.final_pose
        if not ok:
            break
    return result
