"""Plain-text summaries for the terminal, and the problem's HTML summary for notebooks.

Numbers carry their units: lengths and forces in the problem's ``[units]`` (``length``, ``force`` when unnamed),
times in s, angles in rad. A margin that does not apply (no sticking contact, no sliding contact) reads ``none``; one
that is not defined (no desired solution) reads ``-``: the same words as the report (``docs/output-format.md``).
"""

from __future__ import annotations

import html
import math
from typing import Any

from synth.geometry.contact import contact_geometries
from synth.model.problem import Problem

#: What the contact label means, printed once under every list of contacts.
LABEL_LINE = ("  (label 'B v0|f0.e2': type B = a mobile vertex on a fixed edge, A = a mobile edge on a fixed vertex; "
              "v/e and index of the mobile feature | fixed polygon f0 and its feature)")


def _fmt(v: Any) -> str:
    return "(" + ", ".join(f"{float(x):+.4f}" for x in v) + ")"


def goal_lines(problem: Problem) -> list[str]:
    """Whether the goal lies on the listed contacts' C-face / C-edge, and what the motion will do when not."""
    if not problem.contacts:
        return []
    gc = problem.goal_check()
    L = problem.units.of("length")
    where = "C-face" if len(problem.contacts) == 1 else "C-edge"
    if gc.on_contacts:
        out = [f"  goal: on the contacts' {where} (gaps within {gc.tol:.2g} {L})"]
    else:
        worst = max(range(len(gc.gaps)), key=lambda k: abs(gc.gaps[k]))
        g = gc.gaps[worst]
        side = ("on the free side: reaching it would break the contact" if g > 0
                else "inside the fixed object: it cannot be reached")
        out = [f"  goal: NOT on the contacts' {where}: contact [{worst}] {problem.contacts[worst].label()} has gap "
               f"{g:+.3g} {L} at the goal ({side})"]
        if gc.projected is None:
            out.append("    the contacts' C-faces do not meet at the goal's orientation: no motion keeping both "
                       "contacts reaches it")
        else:
            x, y, phi = gc.projected
            out.append(f"    a motion that keeps the contacts ends near ({x:.6g}, {y:.6g}, {phi:.6g}), "
                       f"{gc.distance:.3g} {L} from the goal, and stops at the step limit (it never gets within the "
                       f"goal tolerance {1e-3 * problem.size:.3g} {L})")
            out.append("    move the goal onto the contacts: synth check --project-goal (prints the [goal] table), "
                       "synth simulate --project-goal, or problem.with_goal_on_contacts()")
    if gc.projected is not None:
        off = [k for k, s in enumerate(gc.projected_edge_params) if not -1e-6 <= s <= 1 + 1e-6]
        if off:
            out.append(f"    at the goal the contact point of [{off[0]}] {problem.contacts[off[0]].label()} is off its "
                       f"contact edge (edge parameter {gc.projected_edge_params[off[0]]:.3g}, valid 0..1): the "
                       "contact is lost before the goal")
    return out


def problem_summary(problem: Problem) -> str:
    """One-screen summary of a validated problem (``synth check``, ``Problem.summary()``)."""
    lines = [f"{problem.path}: {problem.name or '(unnamed)'}"]
    m = problem.mobile
    u = problem.units
    L = u.of("length")
    if u.given:
        lines.append(f"  units: length {u.length or '(unnamed)'}, force {u.force or '(unnamed)'}, time s, angle rad")
    lines.append(f"  mobile: {m.n} vertices, area {m.area:.6g}, centroid {_fmt(m.centroid)} in {{T}}")
    for i, f in enumerate(problem.fixed):
        lines.append(f"  fixed[{i}]: {f.n} vertices, area {f.area:.6g}")
    how_rho = " (defaulted: radius of gyration about {T})" if problem.rho_defaulted else " (given)"
    lines.append(f"  rho = {problem.rho:.6g}{how_rho}")
    b = problem.isotropic_damping
    lines.append("  damping: B = " + (f"{b:g} I" if b is not None else "general SPD 3x3") + f" [{u.of('damping')}]")
    s, g = problem.start, problem.goal
    lines.append(f"  start (x, y, phi) = ({s.x:.6g}, {s.y:.6g}, {s.phi:.6g})   "
                 f"goal = ({g.x:.6g}, {g.y:.6g}, {g.phi:.6g})   [{L}, {L}, rad]")
    how = "detected at the start" if problem.contacts_detected else "listed"
    lines.append(f"  contacts ({len(problem.contacts)}, {how}):")
    for i, (c, geo) in enumerate(zip(problem.contacts, contact_geometries(problem), strict=True)):
        inside = "inside edge" if geo.inside_edge(problem.tol) else "OUTSIDE edge"
        flags = []
        if geo.ne_plus <= 0:
            flags.append("n'.e_plus <= 0: sliding with v_f.v < 0 ill-posed")
        if geo.ne_minus <= 0:
            flags.append("n'.e_minus <= 0: sliding with v_f.v > 0 ill-posed")
        extra = ("; " + "; ".join(flags)) if flags else ""
        lines.append(f"    [{i}] {c.label()} ({c.describe()}), mu {c.mu:g}: gap {geo.gap:+.3e}, {inside} "
                     f"(t = {geo.edge_param:.4f}){extra}")
    if problem.contacts:
        lines.append("  " + LABEL_LINE)
    else:
        lines.append("    (none: the mobile polygon is free at the start)")
    lines += goal_lines(problem)
    unc = problem.uncertainty
    if unc is not None:
        lines.append(f"  uncertainty: mu {unc.mu}, normal angle +-{unc.normal_angle:g} rad, position "
                     f"+-{unc.position:g} {L}")
    return "\n".join(lines)


def problem_html(problem: Problem) -> str:
    """``Problem._repr_html_``: the summary as a small table (Jupyter)."""
    s, g = problem.start, problem.goal
    gc = problem.goal_check()
    rows = [("problem", problem.name or problem.path), ("file", problem.path),
            ("contacts", "; ".join(f"{c.label()} ({c.describe()}, mu {c.mu:g})" for c in problem.contacts) or "none"),
            ("rho", f"{problem.rho:.6g}"), ("start (x, y, phi)", f"({s.x:.6g}, {s.y:.6g}, {s.phi:.6g})"),
            ("goal (x, y, phi)", f"({g.x:.6g}, {g.y:.6g}, {g.phi:.6g})"),
            ("goal on the contacts", "yes" if gc.on_contacts else f"no: {gc.distance:.3g} off"),
            ("command", f"speed {problem.command.speed:g}, push {problem.command.push:g}"),
            ("uncertainty", "none" if problem.uncertainty is None else str(problem.uncertainty.to_dict()))]
    body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                   f"{html.escape(v)}</td></tr>" for k, v in rows)
    return f"<table>{body}</table>"


def geometry_text(problem: Problem, d: dict[str, Any]) -> str:
    """Human-readable form of the ``synth geometry`` document."""
    lines = [f"{problem.path}: rho = {d['rho']:.6g}"]
    for i, c in enumerate(d["contacts"]):
        lines.append(f"contact [{i}] {c['label']} ({c['feature']}) gap {c['gap']:+.3e}")
        for k in ("c", "n", "r", "n_prime", "n_hat", "t_r", "t_p", "t_s", "t_q", "friction_vector", "e_plus",
                  "e_minus"):
            lines.append(f"  {'v_f (eq. 9)' if k == 'friction_vector' else k:8s} {_fmt(c[k])}")
        lines.append(f"  n'.e+ = {c['ne_plus']:+.4f}   n'.e- = {c['ne_minus']:+.4f}")
    if "c_edge_tangent" in d:
        lines.append(f"C-edge tangent {_fmt(d['c_edge_tangent'])}")
    return "\n".join(lines)


def num(x: Any, key: str = "") -> str:
    """A JSON value for the terminal: ``None`` is ``none`` for the margins that may not apply, ``-`` otherwise."""
    if x is None:
        return "none" if key in ("stick_friction_margin", "sliding_speed_margin") else "-"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(num(v) for v in x) + "]"
    return str(x)


def _twist(t: dict[str, float]) -> str:
    return f"({t['v_x']:+.4g}, {t['v_y']:+.4g}, {t['omega_rad_s']:+.4g} rad/s)"


def guarantee_line(a: Any) -> str:
    """One line saying whether the command's outcome is guaranteed (what exit status 0 means) and why not."""
    cmd = a.command
    if cmd is None:
        return f"  no command: {a.error}"
    pred = cmd.predicted
    if a.guaranteed:
        return "  GUARANTEED: the predicted outcome is unique and in the desired modes"
    if pred is None:
        return "  NOT GUARANTEED: the outcome was not predicted"
    if pred.status == "none":
        return "  NOT GUARANTEED: the forward model has no solution for this command"
    if pred.status == "ambiguous":
        others = "; ".join(", ".join(s.modes) for s in pred.solutions)
        return f"  NOT GUARANTEED: the outcome is ambiguous ({len(pred.solutions)} solutions: {others})"
    return f"  NOT GUARANTEED: the unique outcome is in other modes ({', '.join(pred.solutions[0].modes)})"


def _margin_lines(d: dict[str, Any], L: str) -> list[str]:
    cs = d.get("certified_set") or {}
    which = "default set" if cs.get("default") else "the problem's [uncertainty]"
    out = [f"  margins (guaranteed: unique and desired throughout): mu in {num(d.get('mu_interval'))}, "
           f"normal angle +-{num(d.get('normal_angle_rad'))} rad, position +-{num(d.get('position'))} {L}",
           f"  certified scale {num(d.get('certified_scale'))} of {which} (mu {num(cs.get('mu'))}, normal angle "
           f"+-{num(cs.get('normal_angle_rad'))} rad, position +-{num(cs.get('position'))} {L})",
           f"  the desired solution exists for mu in {num(d.get('mu_interval_exists'))}; min normal force "
           f"{num(d.get('min_normal_force'))}, sliding-speed margin "
           f"{num(d.get('sliding_speed_margin'), 'sliding_speed_margin')}, stick-friction margin "
           f"{num(d.get('stick_friction_margin'), 'stick_friction_margin')}"]
    lim = d.get("limiting")
    if lim and d.get("holds"):
        out.append(f"  limited by: mu {num(lim['mu'])}, normal angles {num(lim['normal_angle_rad'])} rad, positions "
                   f"{num(lim['position'])} -> {lim['outcome']} {lim['modes']}")
    return out


def command_text(problem: Problem, a: Any) -> str:
    """An assessed command (:class:`synth.analysis.assessment.Assessment`): the command and its twist, its forward
    prediction, whether it is guaranteed, and its margins, for the terminal."""
    cmd = a.command
    d = cmd.to_dict()
    L = problem.units.of("length")
    lines = [f"{problem.path}: {cmd.method}",
             f"  v_c = {_fmt(cmd.v_c)}   v_t = {_fmt(cmd.v_t)}   v_f = {_fmt(cmd.v_f)}   [(v_x, v_y, v_q = rho omega), "
             f"{L}/s]"]
    if "twist_world" in d:
        lines.append(f"  twist (v_x, v_y, omega): world {_twist(d['twist_world'])}, object {{T}} "
                     f"{_twist(d['twist_object'])}   [rho = {problem.rho:.6g} {L}]")
    labels = ", ".join(c.label() for c in problem.contacts)
    lines.append(f"  desired modes: {', '.join(cmd.desired_modes)} (contacts {labels})")
    if cmd.details.get("tie"):
        lines.append(f"  tie: contact(s) {cmd.details['ties']} are to stick (v_t is a pure rotation about the contact "
                     "point, v_t . t_p = 0): the closed form takes Prop. 6's 'otherwise' edge, e_plus")
    if cmd.solver is not None:
        s = cmd.solver
        lines.append(f"  solver {s.name}: {s.status}, residuals {s.primal_residual:.2g}/{s.dual_residual:.2g}, "
                     f"{1e6 * s.solve_time:.0f} us")
    if "certified_scale" in cmd.details and cmd.method == "max-margin":
        lines.append(f"  max-margin: best of {cmd.details['candidates']} candidates: {cmd.details['candidate']}")
        if "why" in cmd.details:
            lines.append(f"  {cmd.details['why']}")
    if cmd.predicted is not None:
        lines.append(f"  forward model: {cmd.predicted.status}")
        for sol in (d["predicted"] or {}).get("solutions", []):
            w = sol.get("wrench_world")
            lines.append(f"    v_o = {_fmt(sol['v_o'])} modes {', '.join(sol['modes'])} lam_n {_fmt(sol['lam_n'])}"
                         + (f", contact wrench (f_x, f_y, tau) ({w['f_x']:+.4g}, {w['f_y']:+.4g}, {w['tau']:+.4g})"
                            if w else ""))
    lines.append(guarantee_line(a))
    if a.margins is not None:
        lines += _margin_lines(a.margins.to_dict(), L)
    elif a.margins_error is not None:
        lines.append(f"  margins: error: {a.margins_error}")
    return "\n".join(lines)


MARGIN_KEYS = ["holds", "unique", "exists", "certified_scale", "mu_interval", "normal_angle_rad", "position",
               "mu_interval_exists", "min_normal_force", "sliding_speed_margin", "stick_friction_margin"]


def margins_table(problem: Problem, out: dict[str, Any]) -> str:
    """The methods' margins side by side (``out``: method -> :meth:`Assessment.to_dict`)."""
    names = list(out)
    w = 30
    L = problem.units.of("length")
    lines = [f"{problem.path}", f"  {'':24s}" + "".join(f"{n:>{w}s}" for n in names)]
    cols = [out[n].get("margins") or {} for n in names]
    lines.append(f"  {'v_c':24s}" + "".join(f"{_fmt(out[n]['v_c']) if 'v_c' in out[n] else 'error':>{w}s}"
                                          for n in names))
    for k in MARGIN_KEYS:
        lines.append(f"  {k:24s}" + "".join(f"{num(c.get(k), k) if c else 'error':>{w}s}" for c in cols))
    cs = next((c.get("certified_set") for c in cols if c), None)
    if cs:
        which = "the default set" if cs.get("default") else "the problem's [uncertainty]"
        lines.append(f"  certified scale is of {which}: mu {num(cs.get('mu'))}, normal angle "
                     f"+-{num(cs.get('normal_angle_rad'))} rad, position +-{num(cs.get('position'))} {L}")
    lines.append("  holds: the predicted outcome is unique and in the desired modes; every margin keeps it so "
                 "throughout (docs/margins.md); none: no contact slides / sticks")
    for n in names:
        if "error" in out[n]:
            lines.append(f"  {n}: {out[n]['error']}")
    return "\n".join(lines)


def predict_text(problem: Problem, v_c: Any, pred: Any, damping: Any) -> str:
    """Every solution of a prediction (``synth predict``). Round-off below 1e-12 of the natural scale prints as 0:
    ``|v_c|_inf`` for speeds, ``|v_c|_inf max(diag B)`` for forces; a non-finite number is never printed as one."""
    vscale = max(abs(float(x)) for x in v_c) or 1.0
    fscale = vscale * max(float(b) for b in damping.diagonal())

    def fmt(x: float, scale: float = vscale) -> str:
        if not math.isfinite(x):
            return "nan" if math.isnan(x) else "inf" if x > 0 else "-inf"
        return f"{x:.6g}" if abs(x) > 1e-12 * scale else "0"

    def vec(a: Any, scale: float = vscale) -> str:
        return "(" + ", ".join(fmt(float(x), scale) for x in a) + ")"

    def rng(r: Any, scale: float = vscale) -> str:
        lo, hi = (float(x) for x in r)
        return f"[{fmt(lo, scale)}, {fmt(hi, scale)}]"

    n = len(pred.solutions)
    out = [f"{problem.name or problem.path}: v_c = {vec(v_c)}  ->  {pred.status} ({n} solution{'s' if n != 1 else ''})"]
    for j, sol in enumerate(pred.solutions, 1):
        tag = "  [velocity family]" if sol.v_o_range is not None else (
            "  [forces indeterminate]" if sol.indeterminate else "")
        w = sol.v_o[2] / problem.rho
        out.append(f"\nsolution {j}: v_o = {vec(sol.v_o)}  (omega {fmt(w, vscale / problem.rho)} rad/s){tag}")
        head = ("contact", "mode", "lam_n", "lam_t", "n'.v_o", "v_f.v_o")
        out.append(f"  {head[0]:<44} {head[1]:<9} " + " ".join(f"{h:>11}" for h in head[2:]))
        for k, spec in enumerate(problem.contacts):
            out.append(f"  {k}: {spec.label():<41} {sol.modes[k]:<9} "
                       f"{fmt(float(sol.lam_n[k]), fscale):>11} {fmt(float(sol.lam_t[k]), fscale):>11} "
                       f"{fmt(float(sol.normal_speed[k])):>11} {fmt(float(sol.sliding_speed[k])):>11}")
            if sol.lam_n_range is not None and sol.lam_t_range is not None:
                out.append(f"     lam_n in {rng(sol.lam_n_range[k], fscale)}, "
                           f"lam_t in {rng(sol.lam_t_range[k], fscale)}")
        r = sol.reaction
        out.append(f"  reaction (F_x, F_y, tau/rho) = {vec(r, fscale)}; wrench (f_x, f_y, tau) = "
                   f"{vec([r[0], r[1], problem.rho * r[2]], fscale)}")
        if sol.v_o_range is not None:
            out.append("  v_o ranges: " + ", ".join(f"{c} in {rng(r_)}" for c, r_ in zip("xyq", sol.v_o_range,
                                                                                         strict=True)))
    out.append(LABEL_LINE)
    return "\n".join(out)


def files_line(files: dict[str, str]) -> str:
    """The last line of a command that wrote files: every path it wrote."""
    return "wrote " + ", ".join(str(v) for v in files.values()) if files else ""
