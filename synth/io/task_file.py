"""Reading and validating task files (TOML with ``[[steps]]``, ``docs/task-format.md``); every failure names the
file, the field and what would be valid."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from synth.errors import ProblemFileError
from synth.geometry.contact import contact_geometry
from synth.geometry.detect import detect_contacts
from synth.io.problem_file import COMMAND_KEYS, FieldReader, make_problem, read_command, read_contact, read_toml
from synth.model.problem import CommandSpec, ContactSpec, Problem
from synth.model.task import UNTIL, Task, TaskStep

TASK_TOP_KEYS = {"name", "mu", "rho", "damping", "mobile", "fixed", "start", "command", "uncertainty", "steps"}


STEP_KEYS = {"name", "goal", "contacts", "command", "until"}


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


def load_source(path: str | Path) -> Problem | Task:
    """Load a problem file or a task file (a file with ``[[steps]]``)."""
    from synth.io.problem_file import make_problem, read_toml

    p = str(path)
    data = read_toml(path)  # the problem files' reader: the same errors (missing, unreadable, not TOML, ...)
    return make_task(data, path=p) if is_task_data(data) else make_problem(data, path=p)
