"""The report's plain-data results: per problem, its commands (:class:`CommandInfo`), their forward outcomes and
margins, the closed-loop runs (:class:`SimInfo`) and pictures; picklable (worker processes) and JSON-ready."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from synth.report.format import _norm, _sub, num

#: How the report names each method: the method names themselves, one vocabulary with the command line, the API and
#: every file (``docs/output-format.md``).
LABELS = {"closed-form": "closed-form", "qp": "qp", "max-margin": "max-margin", "paper-literal": "paper-literal"}


@dataclass
class ErrorInfo:
    """An error caught while analysing a problem: the exception's class name and message."""

    kind: str
    message: str

    @classmethod
    def of(cls, exc: BaseException) -> ErrorInfo:
        """From an exception."""
        return cls(type(exc).__name__, str(exc))

    def short(self) -> str:
        """``Kind: message``."""
        return f"{self.kind}: {self.message}"


@dataclass
class SolutionInfo:
    """One forward-model solution of a command.

    ``deviation`` is ``|v_o - v_t|`` with ``v_t`` the (corrected) desired motion [length/s];
    ``angle`` the angle between ``v_o`` and ``v_t`` [rad] and ``speed_ratio`` ``|v_o| / |v_t|``.
    """

    modes: list[str]
    v_o: list[float]
    lam_n: list[float]
    lam_t: list[float]
    indeterminate: bool
    velocity_family: bool
    deviation: float
    angle: float = math.nan
    speed_ratio: float = math.nan


@dataclass
class CommandInfo:
    """A command, its forward-model outcome and (closed form and QP) its margins.

    ``deviation`` is the largest ``|v_o - v_t|`` over the forward solutions (``nan`` when there is
    none), ``v_t`` being the corrected desired motion; ``desired_ok`` tells whether one of the
    solutions is in the desired modes (those of the corrected ``v_t``).
    """

    method: str
    error: ErrorInfo | None = None
    v_c: list[float] = field(default_factory=list)
    v_t: list[float] = field(default_factory=list)
    v_f: list[float] = field(default_factory=list)
    desired_modes: list[str] = field(default_factory=list)
    status: str = ""
    solutions: list[SolutionInfo] = field(default_factory=list)
    desired_ok: bool = False
    guaranteed: bool = False
    deviation: float = math.nan
    margins: dict[str, Any] | None = None
    margins_error: ErrorInfo | None = None
    details: dict[str, Any] = field(default_factory=dict)
    #: The command's document (``Assessment.to_dict``, as in ``synth command --json``), for ``report.json``.
    document: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether the command was computed."""
        return self.error is None


@dataclass
class SimInfo:
    """A closed-loop run: why it stopped, how close it got, and how clean it was.

    ``robust``: the QP was synthesized over the problem's uncertainty set at every step.
    """

    method: str
    error: ErrorInfo | None = None
    reached_goal: bool = False
    reason: str = ""
    message: str = ""
    final_error: float = math.nan
    final_error_relative: float = math.nan
    steps: int = 0
    sim_time: float = 0.0
    max_penetration: float = math.nan
    max_penetration_relative: float = math.nan
    ambiguous_steps: int = 0
    mode_changes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    robust: bool = False
    #: The run's document (``SimulationResult.to_dict``, as in ``synth simulate --json``), for ``report.json``.
    document: dict[str, Any] = field(default_factory=dict)


@dataclass
class ProblemReport:
    """Everything the report shows about one problem file.

    ``load_error`` is set when the file did not load (then nothing else is); ``error`` when a synth
    error escaped the guarded stages; ``internal_error`` holds the traceback of an unexpected
    exception (a bug). All three are shown in the report as errors.
    ``images`` maps a picture's name (``situation``, ``sim-closed-form``, ``sim-qp``) to PNG bytes.
    """

    index: int
    path: str
    slug: str
    name: str
    load_error: ErrorInfo | None = None
    error: ErrorInfo | None = None
    internal_error: str | None = None
    contacts: list[str] = field(default_factory=list)
    contact_types: list[str] = field(default_factory=list)
    contact_labels: list[str] = field(default_factory=list)
    contact_specs: list[dict[str, Any]] = field(default_factory=list)
    units: dict[str, Any] = field(default_factory=dict)
    rho: float = math.nan
    damping: list[list[float]] = field(default_factory=list)
    isotropic_damping: float | None = None
    start: list[float] = field(default_factory=list)
    goal: list[float] = field(default_factory=list)
    size: float = math.nan
    command: dict[str, Any] = field(default_factory=dict)
    uncertainty: dict[str, Any] | None = None
    desired_v_t: list[float] = field(default_factory=list)
    desired_modes: list[str] = field(default_factory=list)
    desired_error: ErrorInfo | None = None
    closed_form: CommandInfo = field(default_factory=lambda: CommandInfo("closed-form"))
    qp: CommandInfo = field(default_factory=lambda: CommandInfo("qp"))
    max_margin: CommandInfo = field(default_factory=lambda: CommandInfo("max-margin"))
    literal: CommandInfo = field(default_factory=lambda: CommandInfo("paper-literal"))
    qp_nominal_v_c: list[float] | None = None
    qp_nominal_error: ErrorInfo | None = None
    sims: dict[str, SimInfo] = field(default_factory=dict)
    images: dict[str, bytes] = field(default_factory=dict)
    image_errors: dict[str, str] = field(default_factory=dict)
    #: the engine cross-check (:func:`synth.report.engine.engine_info`), None when no engine ran
    engine: dict[str, Any] | None = None
    seconds: float = 0.0

    @property
    def failed(self) -> bool:
        """The file did not load or the analysis hit an unexpected exception."""
        return self.load_error is not None or self.error is not None or self.internal_error is not None

    # Derived comparisons -------------------------------------------------------------------

    def qp_difference(self) -> tuple[float, float]:
        """``|v_c(QP) - v_c(closed form)|`` and the same relative to ``|v_c(closed form)|``."""
        return _difference(self.qp, self.closed_form)

    def literal_difference(self) -> tuple[float, float]:
        """``|v_c(paper-literal) - v_c(closed form)|``, absolute and relative."""
        return _difference(self.literal, self.closed_form)

    def literal_deviation(self) -> tuple[float, float]:
        """How far the paper-literal command's forward motion is from the corrected ``v_t``:
        ``max |v_o - v_t|`` over its forward solutions, absolute and relative to ``|v_t|``."""
        d = self.literal.deviation
        nt = _norm(self.desired_v_t) if self.desired_v_t else math.nan
        return d, (d / nt if nt > 0 else math.nan)

    def why_different(self, rel_tol: float = 1e-6) -> list[str]:
        """Reasons the QP command differs from the closed form, told apart with the nominal QP: the
        uncertainty set moves the QP away from the nominal QP, and anisotropic damping or a sticking
        contact move the nominal QP away from the closed form (an empty list: no difference)."""
        cf, q = self.closed_form.v_c, self.qp.v_c
        if not (cf and q):
            return []
        scale = _norm(cf) or 1.0
        qn = self.qp_nominal_v_c
        out: list[str] = []
        if self.uncertainty is not None:
            sc = self.qp.details.get("scenarios")
            d = math.nan if qn is None else _norm(_sub(q, qn))
            if qn is None or d > rel_tol * scale:
                extra = (" and, for two contacts, maximizes the smallest normal force within the push budget"
                         if len(self.contacts) == 2 else "")
                moved = "" if qn is None else f" (it moves the QP by {num(d, '.3g')} from the nominal QP)"
                out.append(f"the [uncertainty] set: the QP is robust over {sc} scenarios (minimum normal forces and "
                           f"sliding speeds at every vertex of the set){extra}; the closed form knows nothing of "
                           f"it{moved}")
        base = q if qn is None else qn
        if self.uncertainty is None or qn is not None:
            if _norm(_sub(base, cf)) <= rel_tol * scale:
                return out
        nominal: list[str] = []
        if self.isotropic_damping is None and self.damping:
            nominal.append("the damping matrix B is not isotropic: the closed form assumes B = b I (pushing along "
                           "-e gives a reaction along e, v_o = v_t), the QP solves the balance with the actual B")
        if "stick" in self.desired_modes:
            nominal.append("a contact is meant to stick: the closed form pushes along a friction-cone edge (the "
                           "sticking force lies on the cone's boundary, zero friction reserve), the QP pushes "
                           "along n' (tangential force target 0, inside the cone)")
        if self.qp.details.get("auto_margin"):
            nominal.append("the closed form's outcome is ambiguous (the object can also jam, both contacts "
                           "sticking): the QP chooses a command whose forward outcome is unique, keeping -B v_c "
                           "outside the combined friction cone")
        if not nominal and (qn is not None or self.uncertainty is None):
            nominal.append("unexpected: the nominal QP differs from the closed form with B = b I and no sticking "
                           "contact")
        return out + nominal


def _difference(a: CommandInfo, b: CommandInfo) -> tuple[float, float]:
    if not (a.ok and b.ok and a.v_c and b.v_c):
        return math.nan, math.nan
    d = _norm([x - y for x, y in zip(a.v_c, b.v_c, strict=True)])
    nb = _norm(b.v_c)
    return d, (d / nb if nb > 0 else math.nan)


def slugify(text: str) -> str:
    """A file- and anchor-safe name."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.")
    return s or "problem"


#: Closed-loop methods simulated for every problem.
SIM_METHODS: tuple[str, ...] = ("closed-form", "qp")


def image_file(p: ProblemReport, name: str) -> str:
    """File name of a problem's picture in ``img/``."""
    return f"{p.slug}-{name}.png"


@dataclass
class Report:
    """A comparison over problem files: the per-problem results and the run's wall time [s].

    ``total`` is the number of problem files asked for (None: as many as ``problems``); an
    interrupted run has fewer problems (``partial``).
    """

    problems: list[ProblemReport]
    seconds: float
    jobs: int
    files: dict[str, Path] = field(default_factory=dict)
    total: int | None = None

    @property
    def partial(self) -> bool:
        """Whether fewer problems were analysed than asked for (an interrupted run)."""
        return self.total is not None and len(self.problems) < self.total

    def partial_note(self) -> str:
        """``"partial: k of N problems"`` for a partial report, ``""`` otherwise."""
        return f"partial: {len(self.problems)} of {self.total} problems" if self.partial else ""

    @property
    def n_failed(self) -> int:
        """Problems whose file did not load or whose analysis failed unexpectedly."""
        return sum(p.failed for p in self.problems)
