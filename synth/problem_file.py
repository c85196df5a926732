"""Reading and validating problem files (TOML, format in ``docs/problem-format.md``).

Every failure raises :class:`~synth.errors.ProblemFileError` naming the file, the field, the
bad value and what would be valid.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from .contact import contact_geometry
from .detect import detect_contacts
from .errors import ProblemFileError
from .polygon import Polygon, penetration, polygon_defects
from .problem import (
    MAX_DAMPING_CONDITION,
    CommandSpec,
    ContactSpec,
    Pose,
    Problem,
    Uncertainty,
    damping_condition,
    is_spd,
)

TOP_KEYS = {"name", "mu", "rho", "damping", "mobile", "fixed", "start", "goal", "contacts", "command",
            "uncertainty"}
CONTACT_KEYS = {"B": {"type", "mobile_vertex", "fixed", "fixed_edge", "mu"},
                "A": {"type", "mobile_edge", "fixed", "fixed_vertex", "mu"}}
POSE_KEYS = {"x", "y", "phi"}
COMMAND_KEYS = {"speed", "push", "beta"}
UNCERTAINTY_KEYS = {"mu", "normal_angle", "position"}


class FieldReader:
    """Typed access to the parsed TOML with messages that name the file and field."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, field: str, reason: str) -> ProblemFileError:
        """The error for ``field`` (dotted path) with ``reason``."""
        return ProblemFileError(self.path, field, reason)

    def table(self, value: Any, field: str, allowed: set[str]) -> dict[str, Any]:
        """``value`` as a table whose keys are all in ``allowed``."""
        if not isinstance(value, dict):
            raise self.fail(field, f"must be a table, got {type(value).__name__} {value!r}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise self.fail(f"{field}.{unknown[0]}" if field else unknown[0],
                            f"unknown field; valid fields here are {', '.join(sorted(allowed))}")
        return value

    def number(self, value: Any, field: str) -> float:
        """``value`` as a finite number."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(field, f"must be a number, got {type(value).__name__} {value!r}")
        if not math.isfinite(value):
            raise self.fail(field, f"= {value!r} must be finite")
        return float(value)

    def positive(self, value: Any, field: str) -> float:
        """``value`` as a number > 0."""
        x = self.number(value, field)
        if x <= 0:
            raise self.fail(field, f"= {x!r} must be > 0")
        return x

    def nonnegative(self, value: Any, field: str) -> float:
        """``value`` as a number >= 0."""
        x = self.number(value, field)
        if x < 0:
            raise self.fail(field, f"= {x!r} must be >= 0")
        return x

    def integer(self, value: Any, field: str) -> int:
        """``value`` as an integer (an index; booleans are refused)."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"must be an integer index, got {type(value).__name__} {value!r}")
        return value

    def required(self, table: dict[str, Any], key: str, field: str) -> Any:
        """``table[key]``, or the error that it is missing."""
        if key not in table:
            raise self.fail(f"{field}.{key}" if field else key, "is missing (required)")
        return table[key]

    def vertices(self, value: Any, field: str, tol_abs: float = 0.0) -> Polygon:
        """``value`` as a valid counter-clockwise simple polygon (see :func:`synth.polygon.polygon_defects`)."""
        if not isinstance(value, list) or len(value) < 3:
            raise self.fail(field, f"must be a list of at least 3 [x, y] pairs, got {value!r}")
        pts = []
        for k, v in enumerate(value):
            if not isinstance(v, list) or len(v) != 2:
                raise self.fail(f"{field}[{k}]", f"must be an [x, y] pair, got {v!r}")
            pts.append([self.number(v[0], f"{field}[{k}][0]"), self.number(v[1], f"{field}[{k}][1]")])
        arr = np.array(pts)
        scale = float(np.max(np.ptp(arr, axis=0)))
        defects = polygon_defects(arr, max(tol_abs, 1e-9 * max(scale, 1e-300)))
        if defects:
            raise self.fail(field, defects[0])
        return Polygon(arr)

    def pose(self, value: Any, field: str) -> Pose:
        """``value`` as a pose table ``{x, y, phi}`` (``phi`` defaults to 0)."""
        t = self.table(value, field, POSE_KEYS)
        return Pose(self.number(self.required(t, "x", field), f"{field}.x"),
                    self.number(self.required(t, "y", field), f"{field}.y"),
                    self.number(t.get("phi", 0.0), f"{field}.phi"))


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path : str or Path
        A TOML file in the format of ``conventions.md``.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemFileError
        With the file, the field, the bad value and what would be valid.
    """
    return make_problem(read_toml(path), path=str(path))


def read_toml(path: str | Path) -> dict[str, Any]:
    """The parsed TOML document at ``path``; a missing, unreadable or malformed file raises
    :class:`ProblemFileError`."""
    p = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ProblemFileError(p, "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemFileError(p, "", f"cannot be read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(p, "", f"is not valid TOML: {exc}") from None


def make_problem(data: dict[str, Any], path: str = "<data>") -> Problem:
    """Validate problem data (the parsed TOML as a dict) and build a :class:`Problem`."""
    rd = FieldReader(path)
    top = rd.table(data, "", TOP_KEYS)
    name = top.get("name", Path(path).stem if path != "<data>" else "")
    if not isinstance(name, str):
        raise rd.fail("name", f"must be a string, got {name!r}")
    mu = rd.nonnegative(rd.required(top, "mu", ""), "mu")

    mob = rd.table(rd.required(top, "mobile", ""), "mobile", {"vertices"})
    mobile = rd.vertices(rd.required(mob, "vertices", "mobile"), "mobile.vertices")
    fixed_list = rd.required(top, "fixed", "")
    if not isinstance(fixed_list, list) or not fixed_list:
        raise rd.fail("fixed", "must be one or more [[fixed]] tables, each with vertices")
    fixed = []
    for i, f in enumerate(fixed_list):
        ft = rd.table(f, f"fixed[{i}]", {"vertices"})
        fixed.append(rd.vertices(rd.required(ft, "vertices", f"fixed[{i}]"), f"fixed[{i}].vertices"))

    if "rho" in top:
        rho, rho_defaulted = rd.positive(top["rho"], "rho"), False
    else:
        rho, rho_defaulted = mobile.radius_of_gyration, True

    damping = _damping(rd, top.get("damping", 1.0))
    start = rd.pose(rd.required(top, "start", ""), "start")
    goal = rd.pose(rd.required(top, "goal", ""), "goal")
    command = read_command(rd, top.get("command", {}))

    tol = 1e-6 * mobile.diameter
    for where, pose in (("start", start), ("goal", goal)):
        world = mobile.transformed(pose.x, pose.y, pose.phi)
        for i, f in enumerate(fixed):
            why = penetration(world, f.vertices, tol)
            if why is not None:
                why = why.replace("the first", "the mobile polygon").replace("the second", f"fixed[{i}]")
                raise rd.fail(where, f"the mobile polygon overlaps fixed[{i}] at the {where} ({why}); "
                              f"move the {where} so that the polygons only touch")

    raw_contacts = top.get("contacts", [])
    if not isinstance(raw_contacts, list):
        raise rd.fail("contacts", "must be an array of [[contacts]] tables")
    contacts = tuple(read_contact(rd, c, i, mu, mobile, fixed) for i, c in enumerate(raw_contacts))
    keys = [c.key() for c in contacts]
    for i, k in enumerate(keys):
        if k in keys[:i]:
            raise rd.fail(f"contacts[{i}]", f"repeats contacts[{keys.index(k)}] ({contacts[i].describe()}); "
                          "list each basic contact once")

    uncertainty = _uncertainty(rd, top["uncertainty"], mu, contacts) if "uncertainty" in top else None

    problem = Problem(mobile=mobile, fixed=tuple(fixed), mu=mu, rho=rho, rho_defaulted=rho_defaulted,
                      damping=damping, start=start, goal=goal, contacts=contacts, contacts_detected=False,
                      command=command, uncertainty=uncertainty, name=name, path=path)
    for i, c in enumerate(contacts):
        g = contact_geometry(problem, c)
        if abs(g.gap) > problem.tol:
            raise rd.fail(f"contacts[{i}]", f"({c.describe()}) has gap {g.gap:.6g} at the start; a listed "
                          f"contact must hold there (|gap| <= {problem.tol:.3g})")
        if not g.inside_edge(problem.tol):
            edge = f"fixed[{c.fixed}] edge {c.fixed_index}" if c.type == "B" else f"mobile edge {c.mobile_index}"
            raise rd.fail(f"contacts[{i}]", f"({c.describe()}): the contact point ({g.c[0]:.6g}, {g.c[1]:.6g}) "
                          f"lies on the line of {edge} but outside the edge (edge parameter {g.edge_param:.6g}, "
                          "valid 0..1)")
    if not contacts:
        found = detect_contacts(mobile, tuple(fixed), start, problem.tol, mu, rho)
        from dataclasses import replace

        problem = replace(problem, contacts=tuple(found), contacts_detected=True)
    if uncertainty is not None:
        _check_uncertainty_mu(rd, uncertainty, problem.contacts)
    return problem


def _damping(rd: FieldReader, value: Any) -> np.ndarray:
    if isinstance(value, list):
        if len(value) != 3 or any(not isinstance(r, list) or len(r) != 3 for r in value):
            raise rd.fail("damping", f"must be a number b (B = b I) or a 3x3 list of numbers, got {value!r}")
        B = np.array([[rd.number(x, f"damping[{i}][{j}]") for j, x in enumerate(r)] for i, r in enumerate(value)])
        if not np.allclose(B, B.T, rtol=0, atol=1e-12 * float(np.max(np.abs(B)))):
            raise rd.fail("damping", f"= {value!r} is not symmetric; B must be symmetric positive definite")
        if not is_spd(B):
            ev = np.linalg.eigvalsh(B)
            raise rd.fail("damping", f"= {value!r} is not positive definite (eigenvalues "
                          f"{np.round(ev, 6).tolist()}); B must be symmetric positive definite")
        cond = damping_condition(B)
        if cond > MAX_DAMPING_CONDITION:
            raise rd.fail("damping", f"= {value!r} has condition number {cond:.3g} > {MAX_DAMPING_CONDITION:g}: "
                          "B^-1 (the robot's compliance) would be computed with fewer than 8 correct digits, and "
                          "the command would be meaningless; rescale the rotational part (q = rho phi) or the "
                          "stiffest direction so that the eigenvalues of B are within a factor 1e8")
        B.setflags(write=False)
        return B
    b = rd.number(value, "damping")
    if b <= 0:
        raise rd.fail("damping", f"= {b!r} must be > 0 (B = b I must be positive definite)")
    B = b * np.eye(3)
    B.setflags(write=False)
    return B


def read_command(rd: FieldReader, value: Any) -> CommandSpec:
    """The ``[command]`` table: speed, push and beta, validated."""
    t = rd.table(value, "command", COMMAND_KEYS)
    speed = rd.positive(t.get("speed", 1.0), "command.speed")
    push = rd.positive(t.get("push", 1.0), "command.push")
    beta_raw = t.get("beta", [1.0, 1.0])
    if not isinstance(beta_raw, list) or len(beta_raw) != 2:
        raise rd.fail("command.beta", f"must be a list of two positive numbers, got {beta_raw!r}")
    beta = (rd.positive(beta_raw[0], "command.beta[0]"), rd.positive(beta_raw[1], "command.beta[1]"))
    return CommandSpec(speed, push, beta)


def read_contact(rd: FieldReader, value: Any, i: int, mu: float, mobile: Polygon,
                 fixed: list[Polygon]) -> ContactSpec:
    """Contact table ``contacts[i]``, its indices checked against ``mobile`` and ``fixed``."""
    field = f"contacts[{i}]"
    if not isinstance(value, dict):
        raise rd.fail(field, "must be a table")
    kind = rd.required(value, "type", field)
    if kind not in ("A", "B"):
        raise rd.fail(f"{field}.type", f"= {kind!r}; valid: \"A\" (mobile edge against fixed vertex) or "
                      "\"B\" (mobile vertex against fixed edge)")
    rd.table(value, field, CONTACT_KEYS[kind])
    f = rd.integer(rd.required(value, "fixed", field), f"{field}.fixed")
    if not 0 <= f < len(fixed):
        there = ("there is 1 [[fixed]] polygon (valid: 0)" if len(fixed) == 1
                 else f"there are {len(fixed)} [[fixed]] polygons (valid: 0..{len(fixed) - 1})")
        raise rd.fail(f"{field}.fixed", f"= {f}, but {there}")
    nf = fixed[f].n
    if kind == "B":
        mi = rd.integer(rd.required(value, "mobile_vertex", field), f"{field}.mobile_vertex")
        fi = rd.integer(rd.required(value, "fixed_edge", field), f"{field}.fixed_edge")
        if not 0 <= mi < mobile.n:
            raise rd.fail(f"{field}.mobile_vertex", f"= {mi}, but the mobile polygon has {mobile.n} vertices "
                          f"(valid: 0..{mobile.n - 1})")
        if not 0 <= fi < nf:
            raise rd.fail(f"{field}.fixed_edge", f"= {fi}, but fixed[{f}] has {nf} edges (valid: 0..{nf - 1})")
    else:
        mi = rd.integer(rd.required(value, "mobile_edge", field), f"{field}.mobile_edge")
        fi = rd.integer(rd.required(value, "fixed_vertex", field), f"{field}.fixed_vertex")
        if not 0 <= mi < mobile.n:
            raise rd.fail(f"{field}.mobile_edge", f"= {mi}, but the mobile polygon has {mobile.n} edges "
                          f"(valid: 0..{mobile.n - 1})")
        if not 0 <= fi < nf:
            raise rd.fail(f"{field}.fixed_vertex", f"= {fi}, but fixed[{f}] has {nf} vertices (valid: 0..{nf - 1})")
    cmu = rd.nonnegative(value["mu"], f"{field}.mu") if "mu" in value else mu
    return ContactSpec(kind, mi, f, fi, cmu)


def _uncertainty(rd: FieldReader, value: Any, mu: float, contacts: tuple[ContactSpec, ...]) -> Uncertainty:
    t = rd.table(value, "uncertainty", UNCERTAINTY_KEYS)
    interval = None
    if "mu" in t:
        m = t["mu"]
        if not isinstance(m, list) or len(m) != 2:
            raise rd.fail("uncertainty.mu", f"must be an interval [lo, hi], got {m!r}")
        lo, hi = rd.nonnegative(m[0], "uncertainty.mu[0]"), rd.nonnegative(m[1], "uncertainty.mu[1]")
        if lo > hi:
            raise rd.fail("uncertainty.mu", f"= [{lo}, {hi}] is reversed; write [lo, hi] with lo <= hi")
        if not lo <= mu <= hi:
            raise rd.fail("uncertainty.mu", f"= [{lo}, {hi}] excludes the nominal mu = {mu}; "
                          "the interval must contain it")
        interval = (lo, hi)
    angle = rd.nonnegative(t.get("normal_angle", 0.0), "uncertainty.normal_angle")
    if angle >= math.pi / 2:
        raise rd.fail("uncertainty.normal_angle", f"= {angle} rad must be below pi/2")
    pos = rd.nonnegative(t.get("position", 0.0), "uncertainty.position")
    return Uncertainty(interval, angle, pos)


def _check_uncertainty_mu(rd: FieldReader, u: Uncertainty, contacts: tuple[ContactSpec, ...]) -> None:
    if u.mu is None:
        return
    lo, hi = u.mu
    for i, c in enumerate(contacts):
        if not lo <= c.mu <= hi:
            raise rd.fail("uncertainty.mu", f"= [{lo}, {hi}] excludes contacts[{i}].mu = {c.mu}; the interval "
                          "must contain every contact's nominal mu")
