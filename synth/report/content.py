"""The comparison report of ``synth compare``: closed form, QP and the printed paper, problem by problem.

For every problem file the report computes, at the start configuration,

- the closed-form command (Props. 5-8, errata corrected), the QP command (:func:`synth.synthesize`)
  and the printed-paper variant (``closed_form_command(..., paper_literal=True)``);
- the forward-model outcome of each (status, modes, ``v_o``, ``lam_n``, ``lam_t``) and how far the
  predicted motion is from the desired motion ``v_t``;
- the robustness margins (:func:`synth.certify.margins.margins_from_state`) of the closed form and the QP;
- the closed-loop simulation (:func:`synth.analysis.simulation.simulate`) with each method (the QP over the
  problem's uncertainty set at every step when it has one, like the QP command of the tables),

and writes a self-contained HTML page (``index.html``: pictures as base64 PNG data URIs, CSS
inline, no external reference), a Markdown twin (``report.md``, pictures in ``img/``) and the
numbers as JSON (``report.json``). Errors of one problem (a file that does not load, an
ill-posed or infeasible command, a solver failure) are reported in its row and section; they
never stop the run.

The analysis (:func:`analyze_problem`) returns plain data (:class:`ProblemReport`), so that
problems can be analysed in parallel worker processes. Both renderings are made from one small
document model (:class:`Table`, :class:`Para`, ...); HTML rendering is in :mod:`synth.report.html`.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from synth.io.outputs import OutputDir

#: Closed-loop methods simulated for every problem.
SIM_METHODS: tuple[str, ...] = ("closed-form", "qp")

#: Labels of the three commands.
LABELS = {"closed-form": "closed form", "qp": "QP", "max-margin": "max-margin", "paper-literal": "paper-literal"}


# --------------------------------------------------------------------------------------------
# Plain-data results (picklable, JSON-ready apart from the pictures)
# --------------------------------------------------------------------------------------------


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


def _norm(v: Sequence[float]) -> float:
    return math.sqrt(sum(float(x) ** 2 for x in v))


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


# --------------------------------------------------------------------------------------------
# Analysis of one problem (runs in a worker process)
# --------------------------------------------------------------------------------------------


def _floats(a: Any) -> list[float]:
    return [float(x) for x in a]


def _command_info(problem: Any, method: str, v_t_desired: Any, modes_desired: Sequence[str], solver: str | None,
                  with_margins: bool) -> tuple[CommandInfo, Any]:
    """Assess one method's command (:func:`synth.analysis.assessment.assess`); record its outcome and margins."""
    import numpy as np

    from synth.analysis.assessment import assess

    info = CommandInfo(method)
    a = assess(problem, method, solver=solver, with_margins=with_margins)
    if a.command is None:
        assert a.error is not None
        info.error = ErrorInfo.of(a.error)
        return info, None
    cmd = a.command
    info.v_c, info.v_t, info.v_f = _floats(cmd.v_c), _floats(cmd.v_t), _floats(cmd.v_f)
    info.desired_modes = list(cmd.desired_modes)
    info.details = {k: v for k, v in cmd.details.items() if k in ("edges", "scenarios", "robust", "beta",
                                                                   "normal_force_margin", "auto_margin", "tie",
                                                                   "candidate", "why")}
    if cmd.solver is not None:
        info.details["solver"] = f"{cmd.solver.name} ({cmd.solver.status})"
    pred = cmd.predicted
    if pred is not None:
        info.status = pred.status
        vt = None if v_t_desired is None else np.asarray(v_t_desired, dtype=float)
        devs = []
        for s in pred.solutions:
            dev = math.nan if vt is None else float(np.linalg.norm(np.asarray(s.v_o) - vt))
            devs.append(dev)
            ratio = math.nan if vt is None else float(np.linalg.norm(s.v_o) / np.linalg.norm(vt))
            ang = math.nan if vt is None else _angle(_floats(s.v_o), _floats(vt))
            info.solutions.append(SolutionInfo(list(s.modes), _floats(s.v_o), _floats(s.lam_n), _floats(s.lam_t),
                                               bool(s.indeterminate), s.v_o_range is not None, dev, ang, ratio))
        info.deviation = max(devs) if devs else math.nan
        info.desired_ok = bool(modes_desired) and any(list(s.modes) == list(modes_desired) for s in pred.solutions)
        info.guaranteed = (bool(modes_desired) and pred.status == "unique"
                           and list(pred.solutions[0].modes) == list(modes_desired))
    if a.margins is not None:
        info.margins = a.margins.to_dict()
    elif a.margins_error is not None:
        info.margins_error = ErrorInfo.of(a.margins_error)
    return info, cmd


def _sim_info(problem: Any, method: str, solver: str | None) -> tuple[SimInfo, Any]:
    from synth.analysis.simulation import simulate
    from synth.errors import SynthError

    t0 = time.perf_counter()
    # The QP of the report is the robust one when the problem has an uncertainty set: so is the closed loop's.
    unc = problem.uncertainty if method == "qp" else None
    info = SimInfo(method, robust=unc is not None)
    try:
        res = simulate(problem, method, solver=solver, uncertainty=unc)
    except SynthError as exc:
        info.error = ErrorInfo.of(exc)
        info.seconds = time.perf_counter() - t0
        return info, None
    s = res.summary()
    info.reached_goal = res.reached_goal
    info.reason, info.message = res.reason, res.message
    info.final_error = float(res.final_error)
    info.final_error_relative = float(res.final_error) / problem.size
    info.steps = len(res.steps)
    info.sim_time = float(res.steps[-1].t) if res.steps else 0.0
    info.max_penetration = float(res.max_penetration)
    info.max_penetration_relative = float(s["max_penetration_relative"])
    info.ambiguous_steps = int(res.ambiguous_steps)
    info.mode_changes = [f"step {m['step']}: " + ", ".join(f"{c} {mo}" for c, mo in
                                                           zip(m["contacts"], m["modes"], strict=True))
                         for m in s["modes"]]
    info.seconds = time.perf_counter() - t0
    return info, res


def analyze_problem(path: str, index: int = 0, *, solver: str | None = None, images: bool = True) -> ProblemReport:
    """Analyse one problem file for the report; never raises for a problem's own errors.

    Parameters
    ----------
    path : str
        Problem file (TOML).
    index : int
        Position in the report (used in the picture names).
    solver : str, optional
        qpsolvers backend of the QP (default ``"daqp"``).
    images : bool
        Draw the pictures (contact situation and the two closed-loop paths).
    """
    t0 = time.perf_counter()
    stem = Path(path).stem
    rep = ProblemReport(index, str(path), f"{index + 1:02d}-{slugify(stem)}", stem)
    from synth.errors import SynthError

    try:
        _analyze(rep, solver, images)
    except SynthError as exc:  # outside the guarded stages (e.g. the contact state): shown as an error
        rep.error = ErrorInfo.of(exc)
    except Exception as exc:  # noqa: BLE001 - one problem's bug must not stop the report; it is shown
        rep.internal_error = "".join(traceback.format_exception(exc))
    rep.seconds = time.perf_counter() - t0
    return rep


def _analyze(rep: ProblemReport, solver: str | None, images: bool) -> None:
    import numpy as np

    from synth.commands.synthesize import synthesize
    from synth.errors import SynthError
    from synth.geometry.desired import desired_modes, desired_velocity
    from synth.geometry.state import contact_state
    from synth.io.problem_file import load_problem

    try:
        problem = load_problem(rep.path)
    except SynthError as exc:
        rep.load_error = ErrorInfo.of(exc)
        return
    rep.name = problem.name or rep.name
    rep.contacts = [f"{c.describe()} (mu {c.mu:g})" for c in problem.contacts]
    rep.contact_types = [c.type for c in problem.contacts]
    rep.rho = float(problem.rho)
    rep.damping = [[float(x) for x in row] for row in np.asarray(problem.damping)]
    rep.isotropic_damping = problem.isotropic_damping
    rep.start = [problem.start.x, problem.start.y, problem.start.phi]
    rep.goal = [problem.goal.x, problem.goal.y, problem.goal.phi]
    rep.size = float(problem.size)
    c = problem.command
    rep.command = {"speed": c.speed, "push": c.push, "beta": list(c.beta)}
    u = problem.uncertainty
    if u is not None:
        rep.uncertainty = {"mu": None if u.mu is None else list(u.mu), "normal_angle": u.normal_angle,
                           "position": u.position}
    state = contact_state(problem)
    v_t = None
    try:
        v_t = desired_velocity(state.contacts, problem.p1, problem.p2, c.speed, tol=problem.tol)
        rep.desired_v_t = _floats(v_t)
        rep.desired_modes = list(desired_modes(state.contacts, v_t))
    except SynthError as exc:
        rep.desired_error = ErrorInfo.of(exc)
    cmds: dict[str, Any] = {}
    rep.closed_form, cmds["closed-form"] = _command_info(problem, "closed-form", v_t, rep.desired_modes, solver, True)
    rep.qp, cmds["qp"] = _command_info(problem, "qp", v_t, rep.desired_modes, solver, True)
    rep.max_margin, cmds["max-margin"] = _command_info(problem, "max-margin", v_t, rep.desired_modes, solver, True)
    rep.literal, cmds["paper-literal"] = _command_info(problem, "paper-literal", v_t, rep.desired_modes, solver,
                                                       False)
    if u is not None:
        try:
            rep.qp_nominal_v_c = _floats(synthesize(problem, solver=solver, nominal=True, predict=False).v_c)
        except SynthError as exc:
            rep.qp_nominal_error = ErrorInfo.of(exc)
    results: dict[str, Any] = {}
    for method in SIM_METHODS:
        rep.sims[method], results[method] = _sim_info(problem, method, solver)
    if images:
        _draw(rep, problem, v_t, cmds, results)


def _draw(rep: ProblemReport, problem: Any, v_t: Any, cmds: dict[str, Any], results: dict[str, Any]) -> None:
    from synth.report import plot

    def attempt(name: str, make: Callable[[], Any]) -> None:
        try:
            rep.images[name] = plot.figure_png(make())
        except Exception as exc:  # noqa: BLE001 - a picture that fails is reported, not fatal
            rep.image_errors[name] = f"{type(exc).__name__}: {exc}"

    def situation() -> Any:
        fig = plot.draw_contact_situation(problem)
        arrows = [] if v_t is None else [("v_t (desired)", v_t, "#000000")]
        colors = {"closed-form": "#1f77b4", "qp": "#9467bd", "max-margin": "#2ca02c", "paper-literal": "#8c564b"}
        arrows += [(f"v_c {LABELS[k]}", c.v_c, colors[k]) for k, c in cmds.items() if c is not None]
        plot.draw_command_arrows(fig.axes[0], problem, arrows)
        return fig

    attempt("situation", situation)
    for method, res in results.items():
        if res is not None:
            attempt(f"sim-{method}", functools.partial(plot.draw_simulation, problem, res))


# --------------------------------------------------------------------------------------------
# Running over many problems
# --------------------------------------------------------------------------------------------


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


def _progress_line(rep: ProblemReport, done: int, total: int) -> str:
    if rep.load_error is not None:
        what = f"error: {rep.load_error.short()}"
    elif rep.internal_error is not None:
        what = "INTERNAL ERROR (traceback in the report)"
    else:
        parts = []
        for m in SIM_METHODS:
            s = rep.sims.get(m)
            parts.append(f"{m} " + ("error" if s is None or s.error else ("goal" if s.reached_goal else s.reason)))
        errs = [LABELS[c.method] for c in (rep.closed_form, rep.qp, rep.literal) if c.error is not None]
        if errs:
            parts.append("command errors: " + ", ".join(errs))
        what = "; ".join(parts)
    return f"[{done}/{total}] {rep.name}: {what} ({rep.seconds:.1f} s)"


def _default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_all(paths: Sequence[str], *, jobs: int | None = None, solver: str | None = None, images: bool = True,
            progress: bool = True) -> tuple[list[ProblemReport], int]:
    """Analyse every problem (in ``jobs`` worker processes) in input order; one stderr line each.

    A Ctrl-C stops the workers at once and raises :class:`synth.analysis.pool.Interrupted` whose
    ``result`` is ``(finished problems in input order, jobs)``.
    """
    from synth.analysis.pool import Interrupted, deferred_sigint, process_pool

    paths = [str(p) for p in paths]
    n = len(paths)
    jobs = min(_default_jobs() if jobs is None else max(1, jobs), max(1, n))
    out: list[ProblemReport | None] = [None] * n

    def report(rep: ProblemReport, done: int) -> None:
        if progress:
            print(_progress_line(rep, done, n), file=sys.stderr, flush=True)

    try:
        if jobs <= 1:
            for i, p in enumerate(paths):
                rep = analyze_problem(p, i, solver=solver, images=images)
                with deferred_sigint():     # kept and reported, or neither
                    out[i] = rep
                    report(rep, i + 1)
        else:
            import multiprocessing as mp

            # fork: no re-import in the workers, and `python -m synth` has no __main__ guard for spawn.
            method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
            with process_pool(jobs, mp.get_context(method)) as pool:
                call = functools.partial(_analyze_indexed, solver=solver, images=images)
                for done, ((i, p), fut) in enumerate(pool.imap_unordered(call, enumerate(paths)), 1):
                    try:
                        rep = fut.result()
                    except Exception:  # noqa: BLE001 - a crashed worker: report it for that problem
                        stem = Path(p).stem
                        rep = ProblemReport(i, p, f"{i + 1:02d}-{slugify(stem)}", stem,
                                            internal_error=traceback.format_exc())
                    with deferred_sigint():
                        out[i] = rep
                        report(rep, done)
    except KeyboardInterrupt:
        kept = [r for r in out if r is not None]
        raise Interrupted((kept, jobs), len(kept), n, "problems") from None
    return [r for r in out if r is not None], jobs


def _analyze_indexed(item: tuple[int, str], *, solver: str | None, images: bool) -> ProblemReport:
    """:func:`analyze_problem` of ``(index, path)`` (for the pool)."""
    i, p = item
    return analyze_problem(p, i, solver=solver, images=images)


def build_report(paths: Sequence[str], out_dir: str | Path | OutputDir, *, jobs: int | None = None,
                 solver: str | None = None, progress: bool = True) -> Report:
    """Analyse ``paths`` and write ``index.html``, ``report.md``, ``report.json`` and ``img/*.png``
    into ``out_dir`` (see :func:`write_report`).

    Returns the :class:`Report` (``files`` names what was written). On Ctrl-C the problems that
    finished are written as a report marked partial, then :class:`synth.analysis.pool.Interrupted` is
    raised with that :class:`Report` as its ``result``.
    """
    from synth.analysis.pool import Interrupted
    from synth.io.outputs import OutputDir

    out = out_dir if isinstance(out_dir, OutputDir) else OutputDir(out_dir, "compare")
    t0 = time.perf_counter()
    stopped: Interrupted | None = None
    try:
        reps, used = run_all(paths, jobs=jobs, solver=solver, progress=progress)
    except Interrupted as exc:
        stopped = exc
        reps, used = exc.result
    report = Report(reps, 0.0, used, total=len(paths))
    report.seconds = time.perf_counter() - t0
    write_report(report, out)
    if stopped is not None:
        raise Interrupted(report, len(reps), len(paths), "problems")
    return report


def write_report(report: Report, out_dir: str | Path | OutputDir) -> dict[str, Path]:
    """Write the HTML page, the Markdown twin with its pictures, and the JSON numbers, each file
    atomically; a partial report says so in its title, first paragraph and JSON (``partial``).

    ``out_dir`` is a path (the previous report's files there are removed first) or an
    :class:`synth.io.outputs.OutputDir`.
    """
    from synth.io.outputs import OutputDir
    from synth.report.html import render_html

    out = out_dir if isinstance(out_dir, OutputDir) else OutputDir(out_dir, "compare")
    for p in report.problems:
        for name, png in p.images.items():
            out.write_bytes(f"img/{image_file(p, name)}", png)
    doc = document(report)
    title = TITLE
    if report.partial:
        note = report.partial_note()
        title = f"{TITLE} ({note})"
        doc.insert(0, Para(f"{note}: the run was interrupted; the problems not analysed are missing.", "error"))
    js = {"partial": report.partial, "problems_total": len(report.problems) if report.total is None else report.total,
          **report_json(report)}
    files = {"html": out.write_text("index.html", render_html(doc, title=title)),
             "markdown": out.write_text("report.md", render_markdown(doc, title=title)),
             "json": out.write_text("report.json", json.dumps(js, indent=1, allow_nan=False) + "\n")}
    report.files = files
    return files


def image_file(p: ProblemReport, name: str) -> str:
    """File name of a problem's picture in ``img/``."""
    return f"{p.slug}-{name}.png"


def _jsonable(x: Any) -> Any:
    if isinstance(x, float):
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


def report_json(report: Report) -> dict[str, Any]:
    """The report's numbers (``nan`` -> ``null``, infinities as strings); pictures by file name."""
    probs = []
    for p in report.problems:
        d = asdict(p)
        d["images"] = {k: f"img/{image_file(p, k)}" for k in p.images}
        dq, rq = p.qp_difference()
        dl, rl = p.literal_difference()
        ld, lr = p.literal_deviation()
        d["comparison"] = {"qp_vs_closed_form": {"abs": dq, "rel": rq},
                           "literal_vs_closed_form": {"abs": dl, "rel": rl},
                           "literal_motion_vs_v_t": {"abs": ld, "rel": lr}}
        probs.append(d)
    return _jsonable({"seconds": report.seconds, "jobs": report.jobs, "problems": probs})


# --------------------------------------------------------------------------------------------
# Document model, shared by the HTML and Markdown renderings
# --------------------------------------------------------------------------------------------

TITLE = "synth: closed form vs QP vs the printed paper"


@dataclass
class Cell:
    """A table cell: its text, a style class (``ok``, ``bad``, ``err``, ``num``, ``vec``), an
    optional tooltip, and an optional key/value written as ``data-key``/``data-value`` in HTML."""

    text: str
    cls: str = ""
    title: str = ""
    key: str = ""
    value: float | None = None
    colspan: int = 1
    link: str = ""


@dataclass
class Table:
    """A table: ``columns`` are the (flat) column names; ``groups`` optionally a first header row of
    ``(label, span)`` pairs (HTML only; Markdown prefixes the group label to each column)."""

    columns: list[str]
    rows: list[list[Cell]]
    groups: list[tuple[str, int]] | None = None
    id: str = ""
    cls: str = ""
    row_keys: list[str] = field(default_factory=list)


@dataclass
class Heading:
    """A section heading with an anchor."""

    level: int
    text: str
    anchor: str = ""


@dataclass
class Para:
    """A paragraph; ``cls`` ``note``, ``error`` or ``""``."""

    text: str
    cls: str = ""


@dataclass
class Bullets:
    """A bullet list."""

    items: list[str]
    cls: str = ""


@dataclass
class Pre:
    """Preformatted text (tracebacks, messages)."""

    text: str
    cls: str = ""


@dataclass
class Figure:
    """A PNG picture with a caption; ``file`` is its path relative to the report directory."""

    png: bytes
    file: str
    caption: str


@dataclass
class Figures:
    """Pictures side by side."""

    items: list[Figure]


@dataclass
class Side:
    """Blocks side by side (HTML; one after the other in Markdown)."""

    items: list[Heading | Para | Bullets | Pre | Table | Figures]


Block = Heading | Para | Bullets | Pre | Table | Figures | Side


# Number formatting ---------------------------------------------------------------------------


def num(x: float | None, fmt: str = ".4g") -> str:
    """A number for display: ``-`` for None or nan, ``inf`` for infinity, ``0`` for exact zero."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    x = float(x) + 0.0  # no "-0"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:{fmt}}".replace("-", "\u2212")


def vec(v: Sequence[float] | None, fmt: str = "+.4g") -> str:
    """A vector ``(a, b, c)``."""
    if not v:
        return "-"
    return "(" + ", ".join(num(x, fmt) for x in v) + ")"


def pct(x: float) -> str:
    """A ratio as a percentage."""
    if math.isnan(x):
        return "-"
    return num(100 * x, ".0f" if abs(100 * x) >= 10 else ".2g") + "\u00a0%"


def _mark(ok: bool) -> str:
    return "\u2713" if ok else "\u2717"


def _sub(a: Sequence[float], b: Sequence[float]) -> list[float]:
    return [float(x) - float(y) for x, y in zip(a, b, strict=True)] if a and b else []


def _modes(m: Sequence[str]) -> str:
    return ", ".join(m) if m else "-"


# Summary --------------------------------------------------------------------------------------


def _forward_cell(c: CommandInfo, key: str) -> Cell:
    if not c.ok:
        assert c.error is not None
        return Cell(f"error: {c.error.kind}", "err", c.error.message, key)
    n = len(c.solutions)
    text = c.status + (f" ({n})" if c.status == "ambiguous" else "")
    if c.status == "unique" and not c.desired_ok:
        text += " " + _mark(False) + " " + _modes(c.solutions[0].modes)
    else:
        # a check mark only for a guarantee: unique and in the desired modes (an ambiguous outcome is not)
        text += " " + _mark(c.guaranteed)
    cls = "ok" if c.guaranteed else "bad"
    return Cell(text, cls, "; ".join(_modes(s.modes) for s in c.solutions), key)


def _margin_cell(c: CommandInfo, name: str, key: str, fmt: str = ".3g") -> Cell:
    if not c.ok:
        return Cell("error", "err", c.error.short() if c.error else "", key)
    if c.margins_error is not None:
        return Cell("error", "err", c.margins_error.short(), key)
    m = c.margins
    if m is None or not m["holds"]:
        return Cell("not guaranteed", "bad", "the outcome at the nominal state is not unique and desired", key)
    v = m[name]
    if name == "mu_interval":
        lo, hi = (0.0 if abs(x) < 1e-12 else x for x in v)  # rounding noise of the exact interval
        return Cell(f"[{num(lo, '.2g')}, {num(hi, '.2g')}]", "num", "unique and desired throughout", key)
    if v is None:
        return Cell("-", "", "", key)
    return Cell(num(v, fmt), "num", "", key, float(v))


def _sim_cell(p: ProblemReport, method: str, key: str) -> Cell:
    s = p.sims.get(method)
    if s is None:
        return Cell("-", "", "", key)
    if s.error is not None:
        return Cell(f"error: {s.error.kind}", "err", s.error.message, key)
    text = f"{_mark(s.reached_goal)} " + ("" if s.reached_goal else f"{s.reason} ") + num(s.final_error, ".2g")
    return Cell(text, "ok" if s.reached_goal else "bad", s.message, key, s.final_error)


SUMMARY_COLUMNS = ["problem", "contacts", "desired modes", "|\u0394v_c|", "relative", "|\u0394v_c|",
                   "motion off v_t"] + ["CF", "QP"] + ["CF", "QP", "MM"] + ["CF", "QP"] * 5
SUMMARY_GROUPS = [("", 3), ("QP vs closed form", 2), ("paper-literal vs corrected", 2), ("forward model", 2),
                  ("certified scale", 3), ("min normal force", 2), ("\u03bc interval", 2),
                  ("normal-angle tol. (rad)", 2), ("position tol.", 2), ("closed loop, final error", 2)]


def summary_table(report: Report) -> Table:
    """The first table: one row per problem."""
    rows: list[list[Cell]] = []
    keys = []
    for p in report.problems:
        keys.append(p.slug)
        name = Cell(p.name, "name wrap", p.path, "problem", link=f"#{p.slug}")
        if p.load_error is not None:
            rows.append([name, Cell(f"error: {p.load_error.short()}", "err", "", "error",
                                    colspan=len(SUMMARY_COLUMNS) - 1)])
            continue
        if p.error is not None or p.internal_error is not None:
            text = (f"error: {p.error.short()}" if p.error is not None
                    else f"internal error: {(p.internal_error or '').strip().splitlines()[-1]}")
            rows.append([name, Cell(text, "err", "", "error", colspan=len(SUMMARY_COLUMNS) - 1)])
            continue
        dq, rq = p.qp_difference()
        dl, rl = p.literal_difference()
        ld, lr = p.literal_deviation()
        if p.literal.ok:
            lit = Cell(f"{num(dl, '.3g')} ({pct(rl)})", "num wrap", "|v_c(paper-literal) \u2212 v_c(closed form)|",
                       "literal_dvc", dl)
            dev = Cell(f"{num(ld, '.3g')} ({pct(lr)})", "num wrap" if not math.isnan(ld) else "bad",
                       "max |v_o \u2212 v_t| of the paper-literal command's forward motion", "literal_dev", ld)
        else:
            assert p.literal.error is not None
            lit = Cell(f"error: {p.literal.error.kind}", "err", p.literal.error.message, "literal_dvc")
            dev = Cell("-", "", "", "literal_dev")
        diff = (Cell(num(dq, ".3g"), "num", "", "dvc_abs", dq) if not math.isnan(dq)
                else Cell("-", "err" if not (p.qp.ok and p.closed_form.ok) else "", "", "dvc_abs"))
        modes = (Cell(_modes(p.desired_modes), "wrap", "", "modes") if p.desired_error is None
                 else Cell(f"error: {p.desired_error.kind}", "err", p.desired_error.message, "modes"))
        row = [name, Cell(", ".join(p.contact_types) or "none", "", "; ".join(p.contacts), "contacts"), modes,
               diff, Cell(pct(rq), "num", "", "dvc_rel", rq if not math.isnan(rq) else None), lit, dev,
               _forward_cell(p.closed_form, "forward_cf"), _forward_cell(p.qp, "forward_qp")]
        row += [_margin_cell(c, "certified_scale", f"scale_{k}") for c, k in
                ((p.closed_form, "cf"), (p.qp, "qp"), (p.max_margin, "mm"))]
        for name_, key in (("min_normal_force", "fn"), ("mu_interval", "mu"), ("normal_angle", "angle"),
                           ("position", "position")):
            row += [_margin_cell(p.closed_form, name_, f"{key}_cf"), _margin_cell(p.qp, name_, f"{key}_qp")]
        row += [_sim_cell(p, "closed-form", "sim_cf"), _sim_cell(p, "qp", "sim_qp")]
        rows.append(row)
    return Table(SUMMARY_COLUMNS, rows, SUMMARY_GROUPS, id="summary", cls="summary", row_keys=keys)


# Per-problem sections -------------------------------------------------------------------------


def _problem_table(p: ProblemReport) -> Table:
    rows = [[Cell("file"), Cell(p.path)]]
    for i, c in enumerate(p.contacts):
        rows.append([Cell(f"contact [{i}]"), Cell(c)])
    rows.append([Cell("rho"), Cell(num(p.rho, ".6g"))])
    b = p.isotropic_damping
    rows.append([Cell("damping B"), Cell(f"{num(b, 'g')} I" if b is not None
                                         else "; ".join(vec(r, "+.3g") for r in p.damping))])
    rows.append([Cell("start (x, y, phi)"), Cell(vec(p.start, ".6g"))])
    rows.append([Cell("goal (x, y, phi)"), Cell(vec(p.goal, ".6g"))])
    cm = p.command
    rows.append([Cell("command"), Cell(f"speed {num(cm['speed'], 'g')}, push {num(cm['push'], 'g')}, beta "
                                       f"{vec(cm['beta'], 'g')}")])
    u = p.uncertainty
    rows.append([Cell("uncertainty"), Cell("none" if u is None else
                                           f"mu {u['mu']}, normal angle \u00b1{num(u['normal_angle'], 'g')} rad, "
                                           f"position \u00b1{num(u['position'], 'g')}")])
    rows.append([Cell("desired motion v_t"), Cell(vec(p.desired_v_t) if p.desired_error is None
                                                  else f"error: {p.desired_error.short()}",
                                                  "vec" if p.desired_error is None else "err")])
    rows.append([Cell("desired modes"), Cell(_modes(p.desired_modes))])
    rows.append([Cell("analysis time"), Cell(f"{p.seconds:.2f} s")])
    return Table(["", ""], rows, cls="kv")


def _errors_of(*cmds: CommandInfo) -> list[Block]:
    out: list[Block] = []
    for c in cmds:
        if c.error is not None:
            out.append(Para(f"{LABELS[c.method]}: {c.error.short()}", "error"))
    return out


def _commands_blocks(p: ProblemReport) -> list[Block]:
    cf, qp = p.closed_form, p.qp
    blocks: list[Block] = [Heading(3, "Commands: closed form and QP", f"{p.slug}-commands")]
    rows = []
    for q in ("v_c", "v_t", "v_f"):
        a, b = getattr(cf, q), getattr(qp, q)
        rows.append([Cell(q), Cell(vec(a), "vec"), Cell(vec(b), "vec"), Cell(vec(_sub(b, a), "+.3g"), "vec")])
    dq, rq = p.qp_difference()
    rows.append([Cell("|v_c|"), Cell(num(_norm(cf.v_c)) if cf.v_c else "-", "num"),
                 Cell(num(_norm(qp.v_c)) if qp.v_c else "-", "num"),
                 Cell(f"|\u0394v_c| = {num(dq, '.4g')} ({pct(rq)})", "num", "", "dvc_abs", dq)])
    blocks.append(Table(["", "closed form", "QP", "QP \u2212 closed form"], rows, cls="cmp"))
    blocks += _errors_of(cf, qp)
    notes = []
    if cf.ok and cf.details.get("edges"):
        notes.append("closed form pushes along " + ", ".join(cf.details["edges"]) + " (per contact)")
    if qp.ok:
        extra = f", {qp.details['scenarios']} scenario(s)" if "scenarios" in qp.details else ""
        notes.append(f"QP solved by {qp.details.get('solver', '?')}{extra}")
    if p.qp_nominal_v_c is not None and cf.ok:
        d = _norm(_sub(p.qp_nominal_v_c, cf.v_c))
        notes.append(f"QP without the uncertainty set (nominal): |v_c \u2212 v_c(closed form)| = {num(d, '.3g')}")
    elif p.qp_nominal_error is not None:
        notes.append(f"nominal QP: {p.qp_nominal_error.short()}")
    if cf.ok and qp.ok:
        why = p.why_different()
        if not math.isnan(rq) and rq > 1e-6:
            notes.append("why they differ: " + ("; ".join(why) if why else
                                                "no known reason (nominal problem, B = b I): unexpected"))
        else:
            notes.append("the QP reproduces the closed form" + (" (expected: " + "; ".join(why) + ")" if why else ""))
    if notes:
        blocks.append(Bullets(notes, "note"))
    return blocks


def _literal_blocks(p: ProblemReport) -> list[Block]:
    lit, cf = p.literal, p.closed_form
    blocks: list[Block] = [Heading(3, "The printed paper's formulas (paper-literal)", f"{p.slug}-literal"),
                           Para("The closed form exactly as printed: eq. 12 rotating about the reference point "
                                "instead of the contact point, and the friction cone built from the normalized "
                                "n\u0302 instead of n'.", "note")]
    if not lit.ok:
        return blocks + _errors_of(lit)
    rows = []
    for q in ("v_c", "v_t", "v_f"):
        a, b = getattr(cf, q), getattr(lit, q)
        rows.append([Cell(q), Cell(vec(b), "vec"), Cell(vec(a), "vec"), Cell(vec(_sub(b, a), "+.3g"), "vec")])
    blocks.append(Table(["", "paper-literal", "closed form (corrected)", "literal \u2212 corrected"], rows, cls="cmp"))
    blocks += _errors_of(cf)
    dl, rl = p.literal_difference()
    ld, lr = p.literal_deviation()
    items = [f"|\u0394v_c| = {num(dl, '.4g')} ({pct(rl)} of the corrected command)"]
    if lit.v_t and p.desired_v_t:
        ang = _angle(lit.v_t, p.desired_v_t)
        items.append(f"its desired motion v_t is off the corrected one by {num(math.degrees(ang), '.3g')}\u00b0 "
                     f"(|\u0394v_t| = {num(_norm(_sub(lit.v_t, p.desired_v_t)), '.3g')})")
    if lit.solutions:
        items.append(f"forward model: {lit.status}; the motion deviates from the corrected v_t by "
                     f"max |v_o \u2212 v_t| = {num(ld, '.4g')} ({pct(lr)} of |v_t|)")
        for j, s in enumerate(lit.solutions):
            which = f"solution {j + 1}: " if len(lit.solutions) > 1 else ""
            items.append(f"{which}v_o is {num(math.degrees(s.angle), '.3g')}\u00b0 off the direction of v_t, "
                         f"at {num(s.speed_ratio, '.4g')} times its speed")
        got = [_modes(s.modes) for s in lit.solutions]
        items.append(f"modes: {' or '.join(got)} (desired {_modes(p.desired_modes)}) "
                     + (_mark(lit.desired_ok) + (" the desired modes are kept" if lit.desired_ok
                                                 else " the desired modes are lost")))
    elif lit.status:
        items.append(f"forward model: {lit.status} (no quasi-static motion)")
    blocks.append(Bullets(items))
    return blocks


def _angle(a: Sequence[float], b: Sequence[float]) -> float:
    na, nb = _norm(a), _norm(b)
    if na == 0 or nb == 0:
        return math.nan
    c = sum(x * y for x, y in zip(a, b, strict=True)) / (na * nb)
    return math.acos(max(-1.0, min(1.0, c)))


def _forward_blocks(p: ProblemReport) -> list[Block]:
    blocks: list[Block] = [Heading(3, "Forward-model outcomes", f"{p.slug}-forward")]
    rows = []
    for c in (p.closed_form, p.qp, p.literal):
        if not c.ok:
            assert c.error is not None
            rows.append([Cell(LABELS[c.method]), Cell(f"error: {c.error.short()}", "err", colspan=6)])
            continue
        if not c.solutions:
            rows.append([Cell(LABELS[c.method]), Cell(c.status or "-", "bad"), Cell("no solution", colspan=5)])
            continue
        for j, s in enumerate(c.solutions):
            tags = (" [velocity family]" if s.velocity_family else "") + (" [forces indeterminate]"
                                                                           if s.indeterminate else "")
            rows.append([Cell(LABELS[c.method] if j == 0 else ""),
                         Cell(f"{c.status} {_mark(c.desired_ok)}" if j == 0 else "",
                              "ok" if c.status == "unique" and c.desired_ok else "bad"),
                         Cell(_modes(s.modes) + tags), Cell(vec(s.v_o), "vec"), Cell(vec(s.lam_n), "vec"),
                         Cell(vec(s.lam_t), "vec"), Cell(num(s.deviation, ".3g"), "num")])
    blocks.append(Table(["command", "status", "modes", "v_o", "\u03bb_n", "\u03bb_t", "|v_o \u2212 v_t|"], rows,
                        cls="fwd"))
    return blocks


MARGIN_ROWS = [("holds", "guaranteed (unique, desired modes)"), ("exists", "desired solution exists"),
               ("unique", "outcome unique"), ("certified_scale", "certified scale of the uncertainty set"),
               ("mu_interval", "\u03bc interval (guaranteed)"), ("normal_angle", "normal-angle tolerance (rad)"),
               ("position", "position tolerance"), ("mu_interval_exists", "\u03bc interval (desired solution exists)"),
               ("min_normal_force", "min normal force"), ("sliding_speed_margin", "sliding-speed margin"),
               ("stick_friction_margin", "stick friction reserve \u03bc\u03bb_n \u2212 |\u03bb_t|")]


def _margin_value(c: CommandInfo, key: str) -> Cell:
    if not c.ok:
        return Cell("error", "err")
    if c.margins_error is not None:
        return Cell(f"error: {c.margins_error.short()}", "err")
    m = c.margins
    assert m is not None
    v = m[key]
    if isinstance(v, bool):
        return Cell(_mark(v) + (" yes" if v else " no"), "ok" if v else "bad")
    if key in ("mu_interval", "mu_interval_exists"):
        return Cell(f"[{num(v[0], '.4g')}, {num(v[1], '.4g')}]", "num")
    if v is None:
        return Cell("-")
    return Cell(num(v, ".4g"), "num", "", key, float(v))


def _margins_blocks(p: ProblemReport) -> list[Block]:
    cmds = (p.closed_form, p.qp, p.max_margin)
    rows = [[Cell(label)] + [_margin_value(c, key) for c in cmds] for key, label in MARGIN_ROWS]
    cs = next((c.margins["certified_set"] for c in cmds if c.margins), None)
    which = ""
    if cs is not None:
        which = (" The certified scale is of " + ("the default set" if cs["default"] else "the problem's [uncertainty]")
                 + f" (\u03bc {cs['mu']}, normal angle \u00b1{num(cs['normal_angle'], 'g')} rad, position "
                 f"\u00b1{num(cs['position'], 'g')}): the largest s such that every plant in s times it has a unique "
                 "outcome in the desired modes.")
    blocks: list[Block] = [
        Heading(3, "Margins", f"{p.slug}-margins"),
        Table(["margin", "closed form", "QP", "max-margin"], rows, cls="cmp"),
        Para("Every margin is a guarantee: inside it the forward model's outcome is unique and in the desired "
             "modes (the tolerated error on every contact normal and contact position, independently, \u00b1, "
             "and the friction coefficients, all contacts together)." + which, "note")]
    tr = _trade(p)
    if tr:
        blocks.append(Para(tr, "note"))
    if p.max_margin.ok and p.max_margin.details.get("why"):
        blocks.append(Para(f"max-margin: {p.max_margin.details['why']}", "note"))
    return blocks


def _trade(p: ProblemReport) -> str:
    """A sentence when the tracking QP certifies less of the uncertainty set than the max-margin command."""
    q, mm = p.qp, p.max_margin
    if not (q.ok and mm.ok and q.margins and mm.margins):
        return ""
    sq, sm = q.margins["certified_scale"] or 0.0, mm.margins["certified_scale"] or 0.0
    if sm <= sq * (1 + 1e-3) + 1e-12:
        return ""
    return (f"The tracking QP trades margin for tracking: it certifies {num(sq, '.3g')} of the uncertainty set, "
            f"the max-margin command {num(sm, '.3g')}, within the same push budget, by moving "
            f"{num(mm.deviation, '.3g')} off the desired motion v_t (the QP: {num(q.deviation, '.3g')}).")


def _sim_blocks(p: ProblemReport) -> list[Block]:
    blocks: list[Block] = [Heading(3, "Closed loop", f"{p.slug}-sim")]
    sims = [p.sims.get(m) for m in SIM_METHODS]

    def row(label: str, f: Callable[[SimInfo], Cell]) -> list[Cell]:
        cells = [Cell(label)]
        for s in sims:
            if s is None:
                cells.append(Cell("-"))
            elif s.error is not None:
                cells.append(Cell(f"error: {s.error.short()}", "err"))
            else:
                cells.append(f(s))
        return cells

    rows = [row("result", lambda s: Cell(f"{_mark(s.reached_goal)} {s.reason}", "ok" if s.reached_goal else "bad")),
            row("message", lambda s: Cell(s.message)),
            row("final error |p \u2212 p2|", lambda s: Cell(f"{num(s.final_error, '.3g')} "
                                                         f"({num(s.final_error_relative, '.2g')} of size)", "num",
                                                         "", "final_error", s.final_error)),
            row("steps", lambda s: Cell(str(s.steps), "num")),
            row("simulated time", lambda s: Cell(num(s.sim_time, ".4g") + " s", "num")),
            row("max penetration", lambda s: Cell(f"{num(s.max_penetration, '.2g')} "
                                                  f"({num(s.max_penetration_relative, '.2g')} of size)", "num")),
            row("ambiguous steps", lambda s: Cell(str(s.ambiguous_steps), "num")),
            row("mode history", lambda s: Cell("; ".join(s.mode_changes[:6])
                                               + (f"; ... {len(s.mode_changes) - 6} more"
                                                  if len(s.mode_changes) > 6 else ""))),
            row("run time", lambda s: Cell(f"{s.seconds:.2f} s", "num"))]
    blocks.append(Table(["", "closed form", "QP"], rows, cls="cmp"))
    qs = p.sims.get("qp")
    blocks.append(Para("Both runs recompute their command at every control step from the measured pose; the "
                       "forward model with every detected contact is the plant (pessimistic rule: of several "
                       "outcomes, the slowest)." + (" The QP is synthesized over the uncertainty set at every "
                                                     "step, as in the tables above." if qs and qs.robust else ""),
                       "note"))
    figs = [Figure(p.images[f"sim-{m}"], f"img/{image_file(p, f'sim-{m}')}", f"closed loop, {LABELS[m]}")
            for m in SIM_METHODS if f"sim-{m}" in p.images]
    if figs:
        blocks.append(Figures(figs))
    return blocks


def problem_section(p: ProblemReport) -> list[Block]:
    """The blocks of one problem's section."""
    blocks: list[Block] = [Heading(2, f"{p.index + 1}. {p.name}", p.slug)]
    if p.load_error is not None:
        return blocks + [Para(f"The problem file {p.path} could not be loaded.", "error"),
                         Pre(p.load_error.short(), "error")]
    if p.error is not None or p.internal_error is not None:
        if p.error is not None:
            blocks += [Para("The analysis of this problem stopped with an error:", "error"),
                       Pre(p.error.short(), "error")]
        else:
            blocks += [Para("Unexpected error while analysing this problem (a bug in synth):", "error"),
                       Pre(p.internal_error or "", "error")]
        if p.contacts:
            blocks.append(_problem_table(p))
        return blocks
    top: list[Heading | Para | Bullets | Pre | Table | Figures] = [_problem_table(p)]
    if "situation" in p.images:
        top.append(Figures([Figure(p.images["situation"], f"img/{image_file(p, 'situation')}",
                                   "contact situation at the start: contact points, normals (red), friction "
                                   "cones (orange); start (blue), goal (green, dashed); arrows at the reference "
                                   "point: translational part of v_t and of each command")]))
    blocks.append(Side(top))
    for name, err in p.image_errors.items():
        blocks.append(Para(f"picture {name} failed: {err}", "error"))
    blocks += _commands_blocks(p)
    blocks += _literal_blocks(p)
    blocks += _forward_blocks(p)
    blocks += _margins_blocks(p)
    blocks += _sim_blocks(p)
    return blocks


def observations(report: Report) -> list[str]:
    """Findings across problems, for the top of the report."""
    out = []
    ok = [p for p in report.problems if not p.failed and p.closed_form.ok and p.qp.ok]
    same = [p.name for p in ok if p.qp_difference()[1] <= 1e-6]
    diff = [p for p in ok if p.qp_difference()[1] > 1e-6]
    if same:
        out.append(f"the QP reproduces the closed form (|\u0394v_c| \u2264 1e-6 relative) in {len(same)} "
                   f"problem(s): {', '.join(same)}")
    for p in diff:
        why = p.why_different()
        out.append(f"{p.name}: QP and closed form differ by {pct(p.qp_difference()[1])}: "
                   + ("; ".join(why) if why else "no known reason (unexpected)"))
    for p in report.problems:
        if not p.failed and _trade(p):
            out.append(f"{p.name}: {_trade(p)}")
    lost = [p.name for p in report.problems if not p.failed and p.literal.ok and p.literal.solutions
            and not p.literal.desired_ok]
    if lost:
        out.append("the paper-literal command loses the desired contact modes in: " + ", ".join(lost))
    for m in SIM_METHODS:
        bad = [p.name for p in report.problems if not p.failed and m in p.sims and not p.sims[m].reached_goal]
        if bad:
            out.append(f"closed loop with the {LABELS[m]} does not reach the goal in: " + ", ".join(bad))
    errs = [p.name for p in report.problems if p.failed]
    if errs:
        out.append("errors (see their rows and sections): " + ", ".join(errs))
    return out


def document(report: Report) -> list[Block]:
    """The whole report as blocks: summary, observations, then one section per problem."""
    from synth.certify.margins import MU_MAX

    n = len(report.problems)
    blocks: list[Block] = [
        Para(f"{n} problem file(s), analysed in {report.seconds:.1f} s with {report.jobs} worker process(es). "
             "For each problem, at the start configuration: the paper's closed-form command (errata corrected), "
             "the QP command, and the closed form exactly as printed (paper-literal); their forward-model "
             "outcomes, robustness margins and closed-loop runs. After Rosell, Bas\u00e1\u00f1ez and Su\u00e1rez, "
             "Determining compliant motions for planar assembly tasks in the presence of friction.", "lead"),
        Heading(2, "Summary", "summary"),
        summary_table(report),
        Para("CF: closed form; MM: the max-margin command; |\u0394v_c| in length/s. Forward model: status of the "
             "predicted outcome at the start, \u2713 only when it is unique and in the desired modes (a guarantee). "
             "Margins are guarantees for the desired modes; the certified scale is the largest multiple of the "
             "uncertainty set (the default set without [uncertainty]) over which the outcome stays guaranteed. Closed "
             "loop: \u2713 when the goal is reached, and the final distance |p \u2212 p2| in (x, y, q). "
             f"Friction intervals are searched up to \u03bc = {MU_MAX:g}.", "note"),
    ]
    obs = observations(report)
    if obs:
        blocks += [Heading(2, "Observations", "observations"), Bullets(obs)]
    for p in report.problems:
        blocks += problem_section(p)
    return blocks


# Markdown -------------------------------------------------------------------------------------


def _md_escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*").replace("<", "&lt;").replace("\n", " ")


def _md_table(t: Table) -> list[str]:
    cols = list(t.columns)
    if t.groups:
        flat: list[str] = []
        i = 0
        for label, span in t.groups:
            for name in cols[i:i + span]:
                flat.append(f"{label}: {name}" if label else name)
            i += span
        cols = flat
    lines = ["| " + " | ".join(_md_escape(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for row in t.rows:
        cells = []
        for c in row:
            text = _md_escape(c.text)
            if c.link:
                text = f"[{text}]({c.link})"
            if c.cls == "err":
                text = f"**{text}**"
            cells.append(text)
            cells += [""] * (c.colspan - 1)
        cells += [""] * (len(cols) - len(cells))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def render_markdown(blocks: list[Block], *, title: str) -> str:
    """The Markdown twin: same content, pictures referenced as ``img/*.png``."""
    lines = [f"# {title}", ""]
    flat: list[Block] = []
    for b in blocks:
        flat += b.items if isinstance(b, Side) else [b]
    for b in flat:
        if isinstance(b, Heading):
            lines += [f'<a id="{b.anchor}"></a>', "", "#" * b.level + " " + b.text, ""]
        elif isinstance(b, Para):
            text = b.text.replace("<", "&lt;")
            lines += [f"**{text}**" if b.cls == "error" else (f"*{text}*" if b.cls == "note" else text), ""]
        elif isinstance(b, Bullets):
            lines += [f"- {item.replace('<', '&lt;')}" for item in b.items] + [""]
        elif isinstance(b, Pre):
            lines += ["```text", b.text.rstrip("\n"), "```", ""]
        elif isinstance(b, Table):
            lines += _md_table(b) + [""]
        elif isinstance(b, Figures):
            for f in b.items:
                lines += [f"![{f.caption}]({f.file})", "", f"*{f.caption}*", ""]
    return "\n".join(lines).rstrip() + "\n"


__all__ = ["ProblemReport", "Report", "analyze_problem", "build_report", "render_markdown", "run_all",
           "write_report"]
