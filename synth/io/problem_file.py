"""Reading and validating problem files (TOML, format in ``docs/problem-format.md``).

Every failure raises :class:`~synth.errors.ProblemFileError` naming the file, the field, the
bad value and what would be valid.
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from synth.checks import is_number, show
from synth.errors import ProblemFileError
from synth.geometry.contact import contact_geometry
from synth.geometry.detect import detect_contacts
from synth.model.damping import MAX_DAMPING_CONDITION, damping_condition, damping_defect
from synth.model.kinds import KINDS
from synth.model.overlap import penetration
from synth.model.polygon import Polygon
from synth.model.problem import (
    BODY_REACH,
    MAGNITUDE_RANGE,
    MAX_VERTEX_PAIRS,
    MAX_VERTICES,
    MU_MAX,
    PHI_MAX,
    SIZE_RANGE,
    WORLD_REACH,
    CommandSpec,
    ContactSpec,
    Pose,
    Problem,
    Uncertainty,
)
from synth.model.simple import polygon_defects
from synth.model.units import Units

#: Largest problem or task file read [bytes]; a polygon of MAX_VERTICES vertices takes about 0.5 MB.
MAX_FILE_BYTES = 16 * 1024 * 1024

TOP_KEYS = {"name", "mu", "rho", "damping", "mobile", "fixed", "start", "goal", "contacts", "command",
            "uncertainty", "units"}
CONTACT_KEYS = {k.name: {"type", "fixed", "mu", *k.file_keys} for k in KINDS.values()}
PLURAL = {"vertex": "vertices", "edge": "edges"}
POSE_KEYS = {"x", "y", "phi"}
COMMAND_KEYS = {"speed", "push", "beta"}
UNCERTAINTY_KEYS = {"mu", "normal_angle", "position"}
UNITS_KEYS = {"length", "force"}
#: The keys of a physical damping table: ``translational`` [force s/length] and ``rotational`` [force length s/rad]
#: (``D = diag(b_t, b_t, b_r)``), or ``matrix``, the full ``D`` mapping the twist ``(v_x, v_y, omega)`` to the wrench
#: ``(f_x, f_y, tau)``; converted to ``B = S D S`` (:mod:`synth.model.units`).
DAMPING_KEYS = {"translational", "rotational", "matrix"}


class FieldReader:
    """Typed access to the parsed TOML with messages that name the file and field.

    ``size`` is the mobile polygon's diameter once it has been read: world coordinates are bounded by
    ``WORLD_REACH * size`` (see ``docs/problem-format.md``, "Valid ranges").
    """

    def __init__(self, path: str) -> None:
        self.path = path
        self.size: float | None = None

    def fail(self, field: str, reason: str) -> ProblemFileError:
        """The error for ``field`` (dotted path) with ``reason``."""
        return ProblemFileError(self.path, field, reason)

    def table(self, value: Any, field: str, allowed: set[str]) -> dict[str, Any]:
        """``value`` as a table whose keys are all in ``allowed``."""
        if not isinstance(value, dict):
            raise self.fail(field, f"must be a table, got {type(value).__name__} {show(value)}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise self.fail(f"{field}.{unknown[0]}" if field else unknown[0],
                            f"unknown field; valid fields here are {', '.join(sorted(allowed))}")
        return value

    def number(self, value: Any, field: str) -> float:
        """``value`` as a finite number."""
        if not is_number(value):
            raise self.fail(field, f"must be a number, got {type(value).__name__} {show(value)}")
        try:
            x = float(value)
        except OverflowError:
            digits = len(str(abs(int(value))))
            raise self.fail(field, f"= an integer of {digits} digits is beyond the floating-point range "
                            "(about 1.8e308)") from None
        if not math.isfinite(x):
            raise self.fail(field, f"= {x!r} must be finite")
        return x

    def bounded(self, value: Any, field: str, lo: float, hi: float, why: str, *, lo_open: bool = False) -> float:
        """``value`` as a finite number in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``); ``why`` says where the
        range comes from."""
        x = self.number(value, field)
        if x < lo or x > hi or (lo_open and x == lo):
            if lo_open and lo == 0 and x <= 0:
                raise self.fail(field, f"= {x!r} must be > 0")
            if lo == 0 and x < 0:
                raise self.fail(field, f"= {x!r} must be >= 0")
            raise self.fail(field, f"= {x!r} is out of range: valid {'(' if lo_open else '['}{lo:.6g}, {hi:.6g}] "
                            f"({why})")
        return x

    def magnitude(self, value: Any, field: str,
                  why: str = "so that forces, damping x speed, and their squares stay normal floating-point "
                  "numbers") -> float:
        """``value`` as a positive number in ``MAGNITUDE_RANGE`` (damping, speed, push, beta)."""
        x = self.number(value, field)
        if x <= 0:
            raise self.fail(field, f"= {x!r} must be > 0")
        lo, hi = MAGNITUDE_RANGE
        if not lo <= x <= hi:
            raise self.fail(field, f"= {x!r} is out of range: valid [{lo:g}, {hi:g}] ({why})")
        return x

    def length(self, value: Any, field: str) -> float:
        """``value`` as a world coordinate or length: ``|value| <= WORLD_REACH * size``."""
        x = self.number(value, field)
        reach = WORLD_REACH * self.size if self.size is not None else WORLD_REACH * SIZE_RANGE[1]
        if abs(x) > reach:
            raise self.fail(field, f"= {x!r} is out of range: |{field.rsplit('.', 1)[-1]}| <= {reach:.6g}, 1e6 "
                            f"times the mobile polygon's size ({self._size_text()}), keeps rounding errors far "
                            "below the geometric tolerance")
        return x

    def _size_text(self) -> str:
        return f"diameter {self.size:.6g}" if self.size is not None else "not known yet"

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

    def friction(self, value: Any, field: str) -> float:
        """``value`` as a friction coefficient in ``[0, MU_MAX]``."""
        return self.bounded(value, field, 0.0, MU_MAX, "the forward model is exact up to 1e3; real contacts have "
                            "mu below about 10")

    def integer(self, value: Any, field: str) -> int:
        """``value`` as an integer (an index; booleans are refused)."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"must be an integer index, got {type(value).__name__} {show(value)}")
        return value

    def required(self, table: dict[str, Any], key: str, field: str) -> Any:
        """``table[key]``, or the error that it is missing."""
        if key not in table:
            raise self.fail(f"{field}.{key}" if field else key, "is missing (required)")
        return table[key]

    def vertices(self, value: Any, field: str, tol_abs: float = 0.0) -> Polygon:
        """``value`` as a valid counter-clockwise simple polygon (see :func:`synth.model.polygon.polygon_defects`) of
        at most ``MAX_VERTICES`` vertices; once the mobile polygon is known (``size``), every coordinate
        within ``WORLD_REACH * size``."""
        if not isinstance(value, list) or len(value) < 3:
            raise self.fail(field, f"must be a list of at least 3 [x, y] pairs, got {show(value)}")
        if len(value) > MAX_VERTICES:
            raise self.fail(field, f"has {len(value)} vertices, more than the {MAX_VERTICES} allowed per polygon")
        pts = []
        reach = BODY_REACH * SIZE_RANGE[1] if self.size is None else WORLD_REACH * self.size
        for k, v in enumerate(value):
            if not isinstance(v, list) or len(v) != 2:
                raise self.fail(f"{field}[{k}]", f"must be an [x, y] pair, got {show(v)}")
            xy = [self.number(v[0], f"{field}[{k}][0]"), self.number(v[1], f"{field}[{k}][1]")]
            for c in (0, 1):
                if abs(xy[c]) > reach:
                    raise self.fail(f"{field}[{k}][{c}]", f"= {xy[c]!r} is out of range: |coordinate| <= {reach:.6g}"
                                    + (f", 1e6 times the mobile polygon's size ({self._size_text()})"
                                       if self.size is not None else " (1e3 times the largest size, 1e30)"))
            pts.append(xy)
        arr = np.array(pts)
        scale = float(np.max(np.ptp(arr, axis=0)))
        defects = polygon_defects(arr, max(tol_abs, 1e-9 * max(scale, 1e-300)))
        if defects:
            raise self.fail(field, defects[0])
        return Polygon(arr)

    def pose(self, value: Any, field: str) -> Pose:
        """``value`` as a pose table ``{x, y, phi}`` (``phi`` defaults to 0): ``|x|, |y| <= WORLD_REACH * size``,
        ``|phi| <= PHI_MAX``."""
        t = self.table(value, field, POSE_KEYS)
        return Pose(self.length(self.required(t, "x", field), f"{field}.x"),
                    self.length(self.required(t, "y", field), f"{field}.y"),
                    self.bounded(t.get("phi", 0.0), f"{field}.phi", -PHI_MAX, PHI_MAX,
                                 "1e3 rad, about 160 turns, keeps the rotation's rounding error below the tolerance"))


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
    """The parsed TOML document at ``path``; a missing, unreadable, oversized or malformed file raises
    :class:`ProblemFileError`. A UTF-8 byte-order mark is accepted."""
    if not isinstance(path, (str, os.PathLike)):
        raise ProblemFileError(show(path), "", f"the path must be a string or a path-like object, got "
                               f"{type(path).__name__}")
    p = str(path)
    try:
        f = Path(path)
        if not f.is_file():
            raise ProblemFileError(p, "", "file not found" if not f.exists() else "is not a regular file")
        with f.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise ProblemFileError(p, "", f"is larger than {MAX_FILE_BYTES // (1024 * 1024)} MB; a problem file "
                                   "holds a few polygons")
        text = raw.decode("utf-8-sig")
    except ProblemFileError:
        raise
    except (OSError, UnicodeDecodeError, TypeError, ValueError) as exc:
        raise ProblemFileError(p, "", f"cannot be read: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(p, "", f"is not valid TOML: {exc}") from None
    except RecursionError:
        raise ProblemFileError(p, "", "is not valid TOML here: arrays or tables nested too deeply "
                               "(a problem file needs 3 levels)") from None


def make_problem(data: dict[str, Any], path: str = "<data>") -> Problem:
    """Validate problem data (the parsed TOML as a dict) and build a :class:`Problem`.

    Raises :class:`ProblemFileError` naming ``path``, the field and the reason; the valid ranges are those of
    ``docs/problem-format.md``.
    """
    if not isinstance(path, str):
        raise ProblemFileError(show(path), "", f"path must be a string naming the data's origin, got "
                               f"{type(path).__name__}")
    rd = FieldReader(path)
    top = rd.table(plain(data), "", TOP_KEYS)
    name = top.get("name", Path(path).stem if path != "<data>" else "")
    if not isinstance(name, str):
        raise rd.fail("name", f"must be a string, got {show(name)}")
    mu = rd.friction(rd.required(top, "mu", ""), "mu")

    mob = rd.table(rd.required(top, "mobile", ""), "mobile", {"vertices"})
    mobile = read_mobile(rd, rd.required(mob, "vertices", "mobile"), "mobile.vertices")
    fixed_list = rd.required(top, "fixed", "")
    if not isinstance(fixed_list, list) or not fixed_list:
        raise rd.fail("fixed", "must be one or more [[fixed]] tables, each with vertices")
    fixed = []
    for i, f in enumerate(fixed_list):
        ft = rd.table(f, f"fixed[{i}]", {"vertices"})
        fixed.append(rd.vertices(rd.required(ft, "vertices", f"fixed[{i}]"), f"fixed[{i}].vertices"))
    pairs = mobile.n * sum(f.n for f in fixed)
    if pairs > MAX_VERTEX_PAIRS:
        raise rd.fail("fixed", f"the mobile polygon's {mobile.n} vertices and the fixed polygons' "
                      f"{sum(f.n for f in fixed)} make {pairs} vertex pairs, more than the {MAX_VERTEX_PAIRS} that "
                      "contact detection compares at each step; use fewer vertices")

    size = mobile.diameter
    rho_range = (size / BODY_REACH, BODY_REACH * size)
    if "rho" in top:
        rho, rho_defaulted = rd.positive(top["rho"], "rho"), False
        if not rho_range[0] <= rho <= rho_range[1]:
            raise rd.fail("rho", f"= {rho!r} is out of range: valid [{rho_range[0]:.6g}, {rho_range[1]:.6g}], 1e-3 "
                          f"to 1e3 times the mobile polygon's size (diameter {size:.6g})")
    else:
        rho, rho_defaulted = mobile.radius_of_gyration, True
        if not rho_range[0] <= rho <= rho_range[1]:
            raise rd.fail("mobile.vertices", f"give rho: the polygon's radius of gyration {rho:.6g} is not within "
                          f"1e-3 to 1e3 times its size (diameter {size:.6g})")

    units = read_units(rd, top["units"]) if "units" in top else Units()
    damping = _damping(rd, top.get("damping", 1.0), rho)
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
                      command=command, uncertainty=uncertainty, name=name, path=path, units=units)
    for i, c in enumerate(contacts):
        g = contact_geometry(problem, c)
        if abs(g.gap) > problem.tol:
            raise rd.fail(f"contacts[{i}]", f"({c.describe()}) has gap {g.gap:.6g} at the start; a listed "
                          f"contact must hold there (|gap| <= {problem.tol:.3g})")
        if not g.inside_edge(problem.tol):
            edge = c.kind.contact_edge(c.mobile_index, c.fixed, c.fixed_index)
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


def plain(value: Any) -> Any:
    """Problem data with Python objects turned into what a TOML file holds: numpy arrays and tuples into lists, numpy
    scalars into numbers, a :class:`Polygon` into its vertex list, a :class:`Pose` into ``{x, y, phi}``, a
    :class:`ContactSpec`, :class:`CommandSpec`, :class:`Uncertainty` or :class:`Units` into its table. Anything
    else is kept (and checked by :func:`make_problem`)."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, Polygon):
        return value.vertices.tolist()
    if isinstance(value, Pose):
        return {"x": value.x, "y": value.y, "phi": value.phi}
    if isinstance(value, ContactSpec):
        d = value.to_dict()
        del d["label"]
        return d
    if isinstance(value, CommandSpec):
        return {"speed": value.speed, "push": value.push, "beta": list(value.beta)}
    if isinstance(value, Uncertainty):
        out: dict[str, Any] = {"normal_angle": value.normal_angle, "position": value.position}
        if value.mu is not None:
            out["mu"] = list(value.mu)
        return out
    if isinstance(value, Units):
        return {k: v for k, v in (("length", value.length), ("force", value.force)) if v is not None}
    return value


#: The name :meth:`Problem.build` gives its problems' origin (in error messages and ``Problem.path``).
BUILD_PATH = "Problem.build"


def _pose_table(value: Any) -> Any:
    if isinstance(value, (tuple, list, np.ndarray)) and len(value) in (2, 3):
        return dict(zip(("x", "y", "phi"), plain(value), strict=False))
    return value


def build_problem(*, mobile: Any, fixed: Any, start: Any, goal: Any, mu: Any, contacts: Any = None,
                  damping: Any = None, command: Any = None, uncertainty: Any = None, rho: Any = None,
                  units: Any = None, name: str = "") -> Problem:
    """:meth:`synth.Problem.build`: the problem file's data built from Python objects, then :func:`make_problem`."""
    polys: Any = fixed
    if isinstance(fixed, Polygon) or (isinstance(fixed, np.ndarray) and fixed.ndim == 2):
        polys = [{"vertices": fixed}]
    elif isinstance(fixed, (list, tuple, np.ndarray)):
        polys = [{"vertices": f} for f in fixed]
    data: dict[str, Any] = {"name": name, "mu": mu, "mobile": {"vertices": mobile}, "fixed": polys,
                            "start": _pose_table(start), "goal": _pose_table(goal)}
    for key, v in (("contacts", contacts), ("damping", damping), ("command", command),
                   ("uncertainty", uncertainty), ("rho", rho), ("units", units)):
        if v is not None:
            data[key] = v
    return make_problem(data, path=BUILD_PATH)


def read_mobile(rd: FieldReader, value: Any, field: str) -> Polygon:
    """The mobile polygon: valid (:meth:`FieldReader.vertices`), its size (diameter) in ``SIZE_RANGE`` and its
    vertices within ``BODY_REACH * size`` of the origin of {T}; sets ``rd.size``."""
    mobile = rd.vertices(value, field)
    size = mobile.diameter
    lo, hi = SIZE_RANGE
    if not lo <= size <= hi:
        raise rd.fail(field, f"the polygon's size (diameter {size:.6g}) is out of range: valid [{lo:g}, {hi:g}] "
                      "(areas and second moments, size^2 and size^4, must stay normal floating-point numbers); "
                      "choose another unit of length")
    far = np.hypot(mobile.vertices[:, 0], mobile.vertices[:, 1])
    k = int(np.argmax(far))
    if far[k] > BODY_REACH * size:
        raise rd.fail(f"{field}[{k}]", f"is {far[k]:.6g} from the origin of {{T}}, more than 1e3 times the polygon's "
                      f"size (diameter {size:.6g}); put the reference point {{T}} near the object")
    rd.size = size
    return mobile


def read_units(rd: FieldReader, value: Any) -> Units:
    """The ``[units]`` table: ``length`` and ``force``, short unit names (labels of the outputs)."""
    t = rd.table(value, "units", UNITS_KEYS)
    out: dict[str, str] = {}
    for key in sorted(t):
        v = t[key]
        if not isinstance(v, str) or not v.strip() or len(v) > 32 or any(ch in v for ch in "\n\r\t"):
            raise rd.fail(f"units.{key}", f"must be a short unit name such as \"{'m' if key == 'length' else 'N'}\" "
                          f"(1 to 32 characters on one line), got {show(v)}")
        out[key] = v.strip()
    return Units(out.get("length"), out.get("force"))


def _physical_damping(rd: FieldReader, value: dict[str, Any], rho: float) -> list[list[float]]:
    """A physical damping table as ``B = S D S`` in ``(x, y, q)`` (:data:`DAMPING_KEYS`)."""
    from synth.model.units import generalized_damping

    t = rd.table(value, "damping", DAMPING_KEYS)
    if "matrix" in t:
        if set(t) != {"matrix"}:
            raise rd.fail("damping", "give either matrix (the full D) or translational and rotational, not both")
        m = t["matrix"]
        if not isinstance(m, list) or len(m) != 3 or any(not isinstance(r, list) or len(r) != 3 for r in m):
            raise rd.fail("damping.matrix", f"must be a 3x3 list of numbers (the twist (v_x, v_y, omega) to the "
                          f"wrench (f_x, f_y, tau)), got {show(m)}")
        D = np.array([[rd.number(x, f"damping.matrix[{i}][{j}]") for j, x in enumerate(r)] for i, r in enumerate(m)])
    else:
        missing = sorted({"translational", "rotational"} - set(t))
        if missing:
            raise rd.fail(f"damping.{missing[0]}", "is missing: a physical damping table gives translational "
                          "[force s/length] and rotational [force length s/rad], or matrix")
        bt = rd.magnitude(t["translational"], "damping.translational")
        br = rd.magnitude(t["rotational"], "damping.rotational")
        D = np.diag([bt, bt, br])
    return [[float(x) for x in row] for row in generalized_damping(D, rho)]


def _damping(rd: FieldReader, value: Any, rho: float) -> np.ndarray:
    lo, hi = MAGNITUDE_RANGE
    if isinstance(value, dict):
        value = _physical_damping(rd, value, rho)
    if isinstance(value, list):
        if len(value) != 3 or any(not isinstance(r, list) or len(r) != 3 for r in value):
            raise rd.fail("damping", f"must be a number b (B = b I), a 3x3 list of numbers, or a table "
                          f"{{translational, rotational}}, got {show(value)}")
        B = np.array([[rd.number(x, f"damping[{i}][{j}]") for j, x in enumerate(r)] for i, r in enumerate(value)])
        big = float(np.max(np.abs(B)))
        if big > hi:
            raise rd.fail("damping", f"has an entry of magnitude {big:.6g}, out of range: at most {hi:g} (forces, "
                          "damping x speed, and their squares must stay finite)")
        defect = damping_defect(B)
        if defect is not None:
            raise rd.fail("damping", f"= {show(value)} {defect}; B must be symmetric positive definite")
        small = float(np.min(np.linalg.eigvalsh(B)))
        if small < lo:
            raise rd.fail("damping", f"has smallest eigenvalue {small:.6g}, out of range: at least {lo:g} (its "
                          "inverse and squares must stay normal floating-point numbers)")
        cond = damping_condition(B)
        if cond > MAX_DAMPING_CONDITION:
            raise rd.fail("damping", f"= {show(value)} has condition number {cond:.3g} > {MAX_DAMPING_CONDITION:g}: "
                          "B^-1 (the robot's compliance) would be computed with fewer than 8 correct digits, and "
                          "the command would be meaningless; rescale the rotational part (q = rho phi) or the "
                          "stiffest direction so that the eigenvalues of B are within a factor 1e8")
        B.setflags(write=False)
        return B
    b = rd.number(value, "damping")
    if b <= 0:
        raise rd.fail("damping", f"= {b!r} must be > 0 (B = b I must be positive definite)")
    b = rd.magnitude(value, "damping")
    B = b * np.eye(3)
    B.setflags(write=False)
    return B


def read_command(rd: FieldReader, value: Any) -> CommandSpec:
    """The ``[command]`` table: speed, push and beta, validated (each in ``MAGNITUDE_RANGE``)."""
    t = rd.table(value, "command", COMMAND_KEYS)
    speed = rd.magnitude(t.get("speed", 1.0), "command.speed")
    push = rd.magnitude(t.get("push", 1.0), "command.push")
    beta_raw = t.get("beta", [1.0, 1.0])
    if not isinstance(beta_raw, list) or len(beta_raw) != 2:
        raise rd.fail("command.beta", f"must be a list of two positive numbers, got {show(beta_raw)}")
    why = "weights: only their ratio matters"
    beta = (rd.magnitude(beta_raw[0], "command.beta[0]", why), rd.magnitude(beta_raw[1], "command.beta[1]", why))
    return CommandSpec(speed, push, beta)


def read_contact(rd: FieldReader, value: Any, i: int, mu: float, mobile: Polygon,
                 fixed: list[Polygon]) -> ContactSpec:
    """Contact table ``contacts[i]``, its indices checked against ``mobile`` and ``fixed``."""
    field = f"contacts[{i}]"
    if not isinstance(value, dict):
        raise rd.fail(field, "must be a table")
    name = rd.required(value, "type", field)
    if not isinstance(name, str) or name not in KINDS:
        valid = " or ".join(f'"{k.name}" (mobile {k.mobile_feature} against fixed {k.fixed_feature})'
                            for k in sorted(KINDS.values(), key=lambda k: k.name))
        raise rd.fail(f"{field}.type", f"= {show(name)}; valid: {valid}")
    kind = KINDS[name]
    rd.table(value, field, CONTACT_KEYS[name])
    f = rd.integer(rd.required(value, "fixed", field), f"{field}.fixed")
    if not 0 <= f < len(fixed):
        there = ("there is 1 [[fixed]] polygon (valid: 0)" if len(fixed) == 1
                 else f"there are {len(fixed)} [[fixed]] polygons (valid: 0..{len(fixed) - 1})")
        raise rd.fail(f"{field}.fixed", f"= {f}, but {there}")
    indices = []
    for key, feature, poly, owner in ((kind.file_keys[0], kind.mobile_feature, mobile, "the mobile polygon"),
                                      (kind.file_keys[1], kind.fixed_feature, fixed[f], f"fixed[{f}]")):
        k = rd.integer(rd.required(value, key, field), f"{field}.{key}")
        if not 0 <= k < poly.n:
            raise rd.fail(f"{field}.{key}", f"= {k}, but {owner} has {poly.n} {PLURAL[feature]} "
                          f"(valid: 0..{poly.n - 1})")
        indices.append(k)
    mi, fi = indices
    cmu = rd.friction(value["mu"], f"{field}.mu") if "mu" in value else mu
    return ContactSpec(name, mi, f, fi, cmu)


def _uncertainty(rd: FieldReader, value: Any, mu: float, contacts: tuple[ContactSpec, ...]) -> Uncertainty:
    t = rd.table(value, "uncertainty", UNCERTAINTY_KEYS)
    interval = None
    if "mu" in t:
        m = t["mu"]
        if not isinstance(m, list) or len(m) != 2:
            raise rd.fail("uncertainty.mu", f"must be an interval [lo, hi], got {show(m)}")
        lo, hi = rd.friction(m[0], "uncertainty.mu[0]"), rd.friction(m[1], "uncertainty.mu[1]")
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
    pos = rd.length(pos, "uncertainty.position")
    return Uncertainty(interval, angle, pos)


def _check_uncertainty_mu(rd: FieldReader, u: Uncertainty, contacts: tuple[ContactSpec, ...]) -> None:
    if u.mu is None:
        return
    lo, hi = u.mu
    for i, c in enumerate(contacts):
        if not lo <= c.mu <= hi:
            raise rd.fail("uncertainty.mu", f"= [{lo}, {hi}] excludes contacts[{i}].mu = {c.mu}; the interval "
                          "must contain every contact's nominal mu")
