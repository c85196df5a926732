"""A task: a sequence of contact situations (steps) on one world, as a task file describes it
(``docs/task-format.md``)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

from synth.model.polygon import Polygon
from synth.model.problem import CommandSpec, ContactSpec, Pose, Problem, Uncertainty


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


Until = Literal["goal", "contact", "lost"]


UNTIL = ("goal", "contact", "lost")
