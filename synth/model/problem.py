"""The problem: polygons, friction, damping, start and goal, contacts, command and uncertainty.

A :class:`Problem` is what a problem file (``conventions.md``) describes. It is validated
once, when it is built by :func:`synth.load_problem`, so the math code can trust it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from synth._types import Array
from synth.checks import check_index, check_instance, check_number, check_vector, is_number, show
from synth.errors import InputError
from synth.model.goal import GoalCheck, check_goal
from synth.model.kinds import KINDS, ContactKind, kind
from synth.model.polygon import Polygon
from synth.model.units import Units

# ---------------------------------------------------------------- valid ranges (docs/problem-format.md)
# Lengths are relative to ``size``, the mobile polygon's diameter, so that the ranges do not depend on the
# unit of length; the absolute bounds keep every product the code forms (areas, second moments ~ size^4,
# forces ~ damping * speed and their squares) a normal floating-point number.

#: Smallest and largest ``size`` (the mobile polygon's diameter) [length].
SIZE_RANGE = (1e-30, 1e30)
#: ``|x|``, ``|y|`` of the world (fixed vertices, start and goal positions, ``uncertainty.position``) at most
#: ``WORLD_REACH * size``: their rounding error (``2.2e-16 |x|``) stays below ``2.2e-10 size``, far under the
#: geometric tolerance ``1e-6 size``.
WORLD_REACH = 1e6
#: The mobile vertices within ``BODY_REACH * size`` of the origin of {T}, and ``rho`` within
#: ``[size / BODY_REACH, BODY_REACH * size]``: rotated by up to ``PHI_MAX``, a vertex's rounding error stays
#: below ``2.2e-10 size``.
BODY_REACH = 1e3
#: Largest ``|phi|`` of a pose [rad] (about 160 turns).
PHI_MAX = 1e3
#: Largest friction coefficient: the forward model is exact up to it (a friction cone within 0.06 degrees of
#: a half-plane); real contacts have ``mu`` below about 10.
MU_MAX = 1e3
#: Smallest and largest damping eigenvalue, ``speed``, ``push`` and ``beta`` weight: forces
#: (``damping * speed``, up to 1e60) and their squares stay normal floats.
MAGNITUDE_RANGE = (1e-30, 1e30)
#: Most vertices of one polygon (validation is ``O(n log n)``, detection ``O(n_mobile n_fixed)``).
MAX_VERTICES = 10_000
#: Most mobile-vertex x fixed-vertex pairs: contact detection compares each mobile vertex with each fixed
#: edge and each fixed vertex with each mobile edge, at every simulation step (about 0.1 s at 1e6).
MAX_VERTEX_PAIRS = 1_000_000

def check_pose(pose: Any, what: str = "pose") -> Pose:
    """``pose`` if it is a :class:`Pose` of finite numbers, else :class:`InputError`."""
    check_instance(pose, Pose, what)
    for name in ("x", "y", "phi"):
        check_number(getattr(pose, name), f"{what}.{name}")
    return pose


def check_rho(rho: Any, what: str = "rho") -> float:
    """``rho`` as a finite number > 0 [length], else :class:`InputError`."""
    return check_number(rho, what, 0.0, lo_open=True)


@dataclass(frozen=True)
class Pose:
    """Pose of {T} in {W}: position ``(x, y)`` [length] and orientation ``phi`` [rad]."""

    x: float
    y: float
    phi: float

    def generalized(self, rho: float) -> Array:
        """Generalized coordinates ``p = (x, y, q = rho * phi)``, shape ``(3,)`` [length]; ``rho > 0``."""
        if not (type(rho) is float and 0.0 < rho < math.inf):  # the fast path; else check (ints, numpy, bad)
            check_rho(rho)
        return np.array([self.x, self.y, rho * self.phi])

    @staticmethod
    def from_generalized(p: Array, rho: float) -> Pose:
        """Inverse of :meth:`generalized`: ``p`` three finite numbers, ``rho > 0``; raises :class:`InputError`."""
        try:
            if not 0.0 < rho < math.inf or len(p) != 3:
                raise TypeError
            x, y, q = float(p[0]), float(p[1]), float(p[2])
            phi = q / rho
        except (TypeError, ValueError, OverflowError, ZeroDivisionError):
            check_rho(rho)
            check_vector(p, "p = (x, y, q)")
            raise
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(phi)):
            check_vector(p, "p = (x, y, q)")
            raise InputError(f"p = ({x!r}, {y!r}, {q!r}) with rho = {rho!r} gives phi = {phi!r}, not finite")
        return Pose(x, y, phi)

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form: ``{"x", "y", "phi_rad"}`` (``docs/output-format.md``)."""
        return {"x": float(self.x), "y": float(self.y), "phi_rad": float(self.phi)}


@dataclass(frozen=True)
class ContactSpec:
    """One basic contact, by the features involved.

    ``type`` names its kind (:data:`synth.model.kinds.KINDS`): type B, mobile vertex ``mobile_index``
    against edge ``fixed_index`` of fixed polygon ``fixed``; type A, mobile edge ``mobile_index`` against
    vertex ``fixed_index`` of fixed polygon ``fixed``. ``mu`` is the friction coefficient of this contact.
    """

    type: str
    mobile_index: int
    fixed: int
    fixed_index: int
    mu: float

    def __post_init__(self) -> None:
        m, f, k, mu = self.mobile_index, self.fixed, self.fixed_index, self.mu
        if (type(m) is int and type(f) is int and type(k) is int and type(mu) is float and m >= 0 and f >= 0
                and k >= 0 and 0.0 <= mu < math.inf and self.type in KINDS):
            return  # the common case, quickly (contact detection builds these at every simulation step)
        if not isinstance(self.type, str) or self.type not in KINDS:
            kind(self.type, "ContactSpec.type")
        for name in ("mobile_index", "fixed", "fixed_index"):
            k = getattr(self, name)
            if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Integral) or k < 0:
                raise InputError(f"ContactSpec.{name} must be an integer index >= 0, got {show(k)}")
        if not (is_number(self.mu) and 0.0 <= self.mu < math.inf):
            raise InputError(f"ContactSpec.mu = {show(self.mu)} must be a finite number >= 0")

    @property
    def kind(self) -> ContactKind:
        """The contact's kind (:mod:`synth.model.kinds`): its features and C-face."""
        return KINDS[self.type]

    def describe(self) -> str:
        """Readable name, e.g. ``B: mobile vertex 0 / fixed[0] edge 2``."""
        return KINDS[self.type].describe(self.mobile_index, self.fixed, self.fixed_index)

    def label(self) -> str:
        """Short label for tables, files and legends, e.g. ``B v0|f0.e2`` (type; mobile vertex ``v`` or edge ``e``
        and its index; ``|``; fixed polygon ``f0``, its edge or vertex)."""
        return KINDS[self.type].label(self.mobile_index, self.fixed, self.fixed_index)

    def key(self) -> tuple[str, int, int, int]:
        """Identity of the contact, independent of its friction coefficient."""
        return (self.type, self.mobile_index, self.fixed, self.fixed_index)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, with the problem file's keys: ``label``, ``type``, the mobile feature's key
        (``mobile_vertex`` or ``mobile_edge``), ``fixed``, the fixed feature's key, ``mu``."""
        mk, fk = KINDS[self.type].file_keys
        return {"label": self.label(), "type": self.type, mk: int(self.mobile_index), "fixed": int(self.fixed),
                fk: int(self.fixed_index), "mu": float(self.mu)}


@dataclass(frozen=True)
class CommandSpec:
    """Command magnitudes: ``speed = |v_t|`` and ``push = |v_f|`` [length/s]; ``beta`` weights the
    two friction-cone edges of a two-contact command (Prop. 8)."""

    speed: float = 1.0
    push: float = 1.0
    beta: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        check_number(self.speed, "CommandSpec.speed", 0.0, lo_open=True)
        check_number(self.push, "CommandSpec.push", 0.0, lo_open=True)
        if not isinstance(self.beta, (tuple, list)) or len(self.beta) != 2:
            raise InputError(f"CommandSpec.beta must be two numbers > 0, got {show(self.beta)}")
        for k, b in enumerate(self.beta):
            check_number(b, f"CommandSpec.beta[{k}]", 0.0, lo_open=True)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``speed``, ``push`` [length/s], ``beta``."""
        return {"speed": float(self.speed), "push": float(self.push), "beta": [float(b) for b in self.beta]}


@dataclass(frozen=True)
class Uncertainty:
    """Uncertainty set.

    ``mu``: friction interval ``(lo, hi)`` or ``None`` (nominal only); ``normal_angle``: bound on
    the rotation of every contact normal [rad]; ``position``: bound on the displacement of every
    contact point along its contact edge [length].
    """

    mu: tuple[float, float] | None = None
    normal_angle: float = 0.0
    position: float = 0.0

    def __post_init__(self) -> None:
        if self.mu is not None:
            if not isinstance(self.mu, (tuple, list)) or len(self.mu) != 2:
                raise InputError(f"Uncertainty.mu must be an interval (lo, hi) or None, got {show(self.mu)}")
            lo = check_number(self.mu[0], "Uncertainty.mu[0]")
            hi = check_number(self.mu[1], "Uncertainty.mu[1]")
            if lo > hi:
                raise InputError(f"Uncertainty.mu = ({lo!r}, {hi!r}) is reversed; write (lo, hi) with lo <= hi")
        check_number(self.normal_angle, "Uncertainty.normal_angle", 0.0)
        check_number(self.position, "Uncertainty.position", 0.0)

    def scaled(self, s: float, mu_nominal: float) -> Uncertainty:
        """The set shrunk (``s < 1``) or grown about the nominal values by factor ``s >= 0``."""
        check_number(s, "the scale s", 0.0)
        check_number(mu_nominal, "mu_nominal")
        mu = None
        if self.mu is not None:
            lo, hi = self.mu
            mu = (mu_nominal - s * (mu_nominal - lo), mu_nominal + s * (hi - mu_nominal))
        return Uncertainty(mu, s * self.normal_angle, s * self.position)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``mu`` (``[lo, hi]`` or None), ``normal_angle_rad``, ``position`` [length]."""
        return {"mu": None if self.mu is None else [float(x) for x in self.mu],
                "normal_angle_rad": float(self.normal_angle), "position": float(self.position)}


def _upcall(target: str) -> Any:
    """The function ``"module:name"`` of a higher layer, imported when called, never at import time: the
    conveniences a person calls on a :class:`Problem` (:meth:`Problem.build`, :meth:`Problem.summary`,
    :meth:`Problem._repr_html_`) are implemented where their work lives (docs/architecture.md, "Conveniences")."""
    import importlib

    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True, repr=False)
class Problem:
    """A validated contact problem. Build it with :func:`synth.load_problem`, :func:`synth.make_problem` or
    :meth:`Problem.build`.

    Attributes
    ----------
    mobile : Polygon
        The mobile object, vertices in {T}.
    fixed : tuple of Polygon
        The fixed objects, vertices in {W}.
    mu : float
        Default friction coefficient.
    rho : float
        Radius of gyration used for ``q = rho * phi`` [length].
    rho_defaulted : bool
        True when ``rho`` was computed from the mobile polygon rather than given.
    damping : array, shape (3, 3)
        Symmetric positive definite damping matrix ``B`` in generalized coordinates.
    start, goal : Pose
        ``p1`` and ``p2``.
    contacts : tuple of ContactSpec
        The contacts to maintain (listed in the file or detected at the start).
    contacts_detected : bool
        True when ``contacts`` were detected rather than listed.
    command : CommandSpec
    uncertainty : Uncertainty or None
    name, path : str
        Labels.
    units : Units
        The units of its numbers (the ``[units]`` table; unnamed by default). They label outputs only.
    """

    mobile: Polygon
    fixed: tuple[Polygon, ...]
    mu: float
    rho: float
    rho_defaulted: bool
    damping: Array
    start: Pose
    goal: Pose
    contacts: tuple[ContactSpec, ...]
    contacts_detected: bool = False
    command: CommandSpec = field(default_factory=CommandSpec)
    uncertainty: Uncertainty | None = None
    name: str = ""
    path: str = "<data>"
    units: Units = field(default_factory=Units)

    @classmethod
    def build(cls, *, mobile: Any, fixed: Any, start: Any, goal: Any, mu: float, contacts: Any = None,
              damping: Any = None, command: Any = None, uncertainty: Any = None, rho: float | None = None,
              units: Any = None, name: str = "") -> Problem:
        """A validated problem from Python objects, with the problem file's defaults for what is left out.

        ``mobile``: a :class:`Polygon` or an ``(n, 2)`` array of vertices in {T} (counter-clockwise); ``fixed``: a
        list of them in {W} (or one); ``start``, ``goal``: :class:`Pose`, ``(x, y, phi)`` or a dict; ``mu``: the
        friction coefficient; ``contacts``: :class:`ContactSpec` or file-shaped dicts (default: detected at the
        start); ``damping``: ``b``, a 3x3 ``B`` in ``(x, y, q)`` or ``{"translational": N s/m, "rotational":
        N m s/rad}`` (default ``B = I``); ``command``: :class:`CommandSpec` or a dict (default speed 1, push 1);
        ``uncertainty``: :class:`Uncertainty`, a dict or None; ``rho`` (default: the radius of gyration); ``units``:
        :class:`Units` or ``{"length": "m", "force": "N"}``.

        Every check of a problem file applies (``docs/problem-format.md``); a failure raises
        :class:`~synth.errors.ProblemFileError` naming ``Problem.build`` and the field.
        """
        result: Problem = _upcall("synth.io.problem_file:build_problem")(
            mobile=mobile, fixed=fixed, start=start, goal=goal, mu=mu, contacts=contacts, damping=damping,
            command=command, uncertainty=uncertainty, rho=rho, units=units, name=name)
        return result

    def __repr__(self) -> str:
        s, g = self.start, self.goal
        contacts = ", ".join(c.label() for c in self.contacts) or "none"
        extra = "" if self.uncertainty is None else ", uncertain"
        return (f"Problem({self.name or self.path!r}, contacts [{contacts}], mu {self.mu:g}, start ({s.x:.4g}, "
                f"{s.y:.4g}, {s.phi:.4g}), goal ({g.x:.4g}, {g.y:.4g}, {g.phi:.4g}){extra})")

    def summary(self) -> str:
        """What ``synth check`` prints: polygons, rho, damping, start and goal, each contact with its gap at the
        start, and whether the goal is on the contacts."""
        text: str = _upcall("synth.report.text:problem_summary")(self)
        return text

    def _repr_html_(self) -> str:
        """The summary as an HTML table (Jupyter)."""
        html: str = _upcall("synth.report.text:problem_html")(self)
        return html

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``docs/output-format.md``, ``problem`` in ``synth check --json``)."""
        return {"name": self.name, "path": self.path, "mu": float(self.mu), "rho": float(self.rho),
                "rho_defaulted": bool(self.rho_defaulted), "size": float(self.size),
                "damping": [[float(x) for x in row] for row in np.asarray(self.damping)],
                "damping_isotropic": self.isotropic_damping,
                "mobile": {"vertices": self.mobile.vertices.tolist()},
                "fixed": [{"vertices": f.vertices.tolist()} for f in self.fixed],
                "start": self.start.to_dict(), "goal": self.goal.to_dict(),
                "contacts": [c.to_dict() for c in self.contacts], "contacts_detected": bool(self.contacts_detected),
                "command": self.command.to_dict(),
                "uncertainty": None if self.uncertainty is None else self.uncertainty.to_dict(),
                "units": self.units.to_dict()}

    def goal_check(self) -> GoalCheck:
        """Where the goal is relative to the listed contacts' C-faces (:mod:`synth.model.goal`)."""
        g = self.goal
        return check_goal(self.mobile, self.fixed, self.contacts, (g.x, g.y, g.phi), self.tol)

    def with_goal_on_contacts(self) -> Problem:
        """A copy whose goal lies on the contacts' C-face (one contact) or C-edge (two): the goal's orientation
        kept, its position moved the least (:mod:`synth.model.goal`). ``self`` when the goal is already on them.

        Raises
        ------
        IllPosedError
            When the C-faces do not meet at the goal's orientation, or the moved goal overlaps a fixed polygon.
        """
        from dataclasses import replace

        from synth.errors import IllPosedError
        from synth.model.overlap import penetration

        gc = self.goal_check()
        if gc.on_contacts:
            return self
        if gc.projected is None:
            raise IllPosedError(f"{self.path}: the contacts' C-faces do not meet at the goal's orientation "
                                f"phi = {self.goal.phi:.6g}: there is no goal on them to move to")
        goal = Pose(*gc.projected)
        world = self.mobile.transformed(goal.x, goal.y, goal.phi)
        for i, f in enumerate(self.fixed):
            why = penetration(world, f.vertices, self.tol)
            if why is not None:
                raise IllPosedError(f"{self.path}: the goal moved onto the contacts, ({goal.x:.6g}, {goal.y:.6g}, "
                                    f"{goal.phi:.6g}), overlaps fixed[{i}]; choose a goal on the contacts by hand")
        return replace(self, goal=goal)

    @cached_property
    def size(self) -> float:
        """Characteristic length: the mobile polygon's diameter [length]."""
        return self.mobile.diameter

    @property
    def tol(self) -> float:
        """Geometric tolerance on gaps and edge parameters: ``1e-6 * size`` [length]."""
        return 1e-6 * self.size

    @property
    def p1(self) -> Array:
        """Start in generalized coordinates, shape ``(3,)``."""
        return self.start.generalized(self.rho)

    @property
    def p2(self) -> Array:
        """Goal in generalized coordinates, shape ``(3,)``."""
        return self.goal.generalized(self.rho)

    @property
    def isotropic_damping(self) -> float | None:
        """``b`` when ``B = b I``, else ``None``."""
        b = float(self.damping[0, 0])
        return b if np.allclose(self.damping, b * np.eye(3), rtol=0, atol=1e-15 * b) else None

    def with_contacts(self, contacts: tuple[ContactSpec, ...]) -> Problem:
        """Copy with other contacts (their features checked against the polygons; the gaps are not re-validated)."""
        from dataclasses import replace

        return replace(self, contacts=check_specs(self, contacts), contacts_detected=False)


def check_problem(problem: Any, what: str = "problem") -> Problem:
    """``problem`` if it is a :class:`Problem`, else :class:`InputError` (build one with ``synth.load_problem``)."""
    if not isinstance(problem, Problem):
        raise InputError(f"{what} must be a Problem (from synth.load_problem or synth.make_problem), got "
                         f"{type(problem).__name__} {show(problem)}")
    return problem


def check_spec(problem: Problem, spec: Any, what: str = "spec") -> ContactSpec:
    """``spec`` if it is a :class:`ContactSpec` whose features exist in ``problem``'s polygons, else
    :class:`InputError` naming the index that is out of range."""
    check_instance(spec, ContactSpec, what)
    check_index(spec.fixed, len(problem.fixed), f"{what}.fixed")
    check_index(spec.mobile_index, problem.mobile.n, f"{what}.mobile_index")
    check_index(spec.fixed_index, problem.fixed[spec.fixed].n, f"{what}.fixed_index")
    return spec


def check_specs(problem: Problem, specs: Any, what: str = "contacts") -> tuple[ContactSpec, ...]:
    """``specs`` as a tuple of :func:`check_spec`-valid contacts of ``problem``."""
    if not isinstance(specs, (tuple, list)):
        raise InputError(f"{what} must be a tuple of ContactSpec, got {type(specs).__name__} {show(specs)}")
    return tuple(check_spec(problem, c, f"{what}[{k}]") for k, c in enumerate(specs))
