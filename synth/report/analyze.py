"""The analysis of one problem file for the report (runs in a worker process; never raises for the problem's own
errors): the closed-form, QP, max-margin and paper-literal commands assessed (:func:`synth.analysis.assessment.assess`),
both closed loops simulated, the pictures drawn."""

from __future__ import annotations

import functools
import math
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from synth.report.format import _angle
from synth.report.results import (
    LABELS,
    SIM_METHODS,
    CommandInfo,
    ErrorInfo,
    ProblemReport,
    SimInfo,
    SolutionInfo,
    slugify,
)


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
    info.document = a.to_dict()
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
    s = res.to_dict()
    info.document = s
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


def analyze_problem(path: str, index: int = 0, *, solver: str | None = None, images: bool = True,
                    engine: str | None = None) -> ProblemReport:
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
    engine : str, optional
        Also cross-check both commands on this engine (``"mujoco"`` or ``"drake"``, installed).
    """
    t0 = time.perf_counter()
    stem = Path(path).stem
    rep = ProblemReport(index, str(path), f"{index + 1:02d}-{slugify(stem)}", stem)
    from synth.errors import SynthError

    try:
        _analyze(rep, solver, images, engine)
    except SynthError as exc:  # outside the guarded stages (e.g. the contact state): shown as an error
        rep.error = ErrorInfo.of(exc)
    except Exception as exc:  # noqa: BLE001 - one problem's bug must not stop the report; it is shown
        rep.internal_error = "".join(traceback.format_exception(exc))
    rep.seconds = time.perf_counter() - t0
    return rep


def _analyze(rep: ProblemReport, solver: str | None, images: bool, engine: str | None = None) -> None:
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
    rep.contacts = [f"{c.label()}: {c.describe()} (mu {c.mu:g})" for c in problem.contacts]
    rep.contact_types = [c.type for c in problem.contacts]
    rep.contact_labels = [c.label() for c in problem.contacts]
    rep.contact_specs = [c.to_dict() for c in problem.contacts]
    rep.units = problem.units.to_dict()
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
        rep.uncertainty = u.to_dict()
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
    if engine is not None:
        from synth.report.engine import engine_info

        try:
            rep.engine, png = engine_info(problem, results, engine)
        except SynthError as exc:  # the engine cannot represent the problem: said in the report
            cells = {m: {"text": f"error: {type(exc).__name__}", "ok": None, "title": str(exc)} for m in SIM_METHODS}
            rep.engine = {"engine": engine, "engine_version": "", "cells": cells, "wall_time_s": 0.0}
            png = None
        if png is not None and images:
            rep.images["engine-paths"] = png


def figures(problem: Any, v_t: Any, cmds: dict[str, Any], results: dict[str, Any]) -> dict[str, Callable[[], Any]]:
    """The report's pictures of one problem, by name, each a function that draws its matplotlib figure: the contact
    situation with the commands (``situation``), and per closed-loop run its path (``sim-<method>``) and time plots
    (``time-<method>``). Every figure has axis units, a legend and a caption (:mod:`synth.report.plot`)."""
    from synth.report import plot, timeplot

    def situation() -> Any:
        fig = plot.draw_contact_situation(problem)
        arrows = [] if v_t is None else [("v_t (desired motion)", v_t, "#000000")]
        colors = {"closed-form": "#1f77b4", "qp": "#9467bd", "max-margin": "#2ca02c", "paper-literal": "#8c564b"}
        arrows += [(f"v_c {LABELS[k]}", c.v_c, colors[k]) for k, c in cmds.items() if c is not None]
        plot.draw_command_arrows(fig.axes[0], problem, arrows)
        return fig

    out: dict[str, Callable[[], Any]] = {"situation": situation}
    for method, res in results.items():
        if res is not None:
            out[f"sim-{method}"] = functools.partial(plot.draw_simulation, problem, res)
            out[f"time-{method}"] = functools.partial(timeplot.draw_time_plots, problem, res)
    return out


def _draw(rep: ProblemReport, problem: Any, v_t: Any, cmds: dict[str, Any], results: dict[str, Any]) -> None:
    from synth.report import plot

    for name, make in figures(problem, v_t, cmds, results).items():
        try:
            rep.images[name] = plot.figure_png(make())
        except Exception as exc:  # noqa: BLE001 - a picture that fails is reported, not fatal
            rep.image_errors[name] = f"{type(exc).__name__}: {exc}"
