"""Plain-text summaries for the terminal."""

from __future__ import annotations

from typing import Any

from synth.geometry.contact import contact_geometries
from synth.model.problem import Problem


def _fmt(v: Any) -> str:
    return "(" + ", ".join(f"{float(x):+.4f}" for x in v) + ")"


def problem_summary(problem: Problem) -> str:
    """One-screen summary of a validated problem."""
    lines = [f"{problem.path}: {problem.name or '(unnamed)'}"]
    m = problem.mobile
    lines.append(f"  mobile: {m.n} vertices, area {m.area:.6g}, centroid {_fmt(m.centroid)} in {{T}}")
    for i, f in enumerate(problem.fixed):
        lines.append(f"  fixed[{i}]: {f.n} vertices, area {f.area:.6g}")
    how_rho = " (defaulted: radius of gyration about {T})" if problem.rho_defaulted else " (given)"
    lines.append(f"  rho = {problem.rho:.6g}{how_rho}")
    b = problem.isotropic_damping
    lines.append("  damping: B = " + (f"{b:g} I" if b is not None else "general SPD 3x3"))
    s, g = problem.start, problem.goal
    lines.append(f"  start (x, y, phi) = ({s.x:.6g}, {s.y:.6g}, {s.phi:.6g})   "
                 f"goal = ({g.x:.6g}, {g.y:.6g}, {g.phi:.6g})")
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
        lines.append(f"    [{i}] {c.describe()}, mu {c.mu:g}: gap {geo.gap:+.3e}, {inside} "
                     f"(t = {geo.edge_param:.4f}){extra}")
    if not problem.contacts:
        lines.append("    (none: the mobile polygon is free at the start)")
    u = problem.uncertainty
    if u is not None:
        lines.append(f"  uncertainty: mu {u.mu}, normal angle +-{u.normal_angle:g} rad, position +-{u.position:g}")
    return "\n".join(lines)


def geometry_text(problem: Problem, d: dict[str, Any]) -> str:
    """Human-readable form of the ``synth geometry`` document."""
    lines = [f"{problem.path}: rho = {d['rho']:.6g}"]
    for i, c in enumerate(d["contacts"]):
        lines.append(f"contact [{i}] {c['feature']} gap {c['gap']:+.3e}")
        for k in ("c", "n", "r", "n_prime", "n_hat", "t_r", "t_p", "t_s", "t_q", "v_f", "e_plus", "e_minus"):
            lines.append(f"  {k:8s} {_fmt(c[k])}")
        lines.append(f"  n'.e+ = {c['ne_plus']:+.4f}   n'.e- = {c['ne_minus']:+.4f}")
    if "c_edge_tangent" in d:
        lines.append(f"C-edge tangent {_fmt(d['c_edge_tangent'])}")
    return "\n".join(lines)


def _num(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_num(v) for v in x) + "]"
    return str(x)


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


def _margin_lines(d: dict[str, Any]) -> list[str]:
    cs = d.get("certified_set") or {}
    which = "default set" if cs.get("default") else "the problem's [uncertainty]"
    out = [f"  margins (guaranteed: unique and desired throughout): mu in {_num(d.get('mu_interval'))}, "
           f"normal angle +-{_num(d.get('normal_angle'))} rad, position +-{_num(d.get('position'))}",
           f"  certified scale {_num(d.get('certified_scale'))} of {which} (mu {_num(cs.get('mu'))}, normal angle "
           f"+-{_num(cs.get('normal_angle'))} rad, position +-{_num(cs.get('position'))})",
           f"  the desired solution exists for mu in {_num(d.get('mu_interval_exists'))}; min normal force "
           f"{_num(d.get('min_normal_force'))}, sliding-speed margin {_num(d.get('sliding_speed_margin'))}, "
           f"stick-friction margin {_num(d.get('stick_friction_margin'))}"]
    lim = d.get("limiting")
    if lim and d.get("holds"):
        out.append(f"  limited by: mu {_num(lim['mu'])}, normal angles {_num(lim['normal_angle'])}, positions "
                   f"{_num(lim['position'])} -> {lim['outcome']} {lim['modes']}")
    return out


def command_text(problem: Problem, a: Any) -> str:
    """An assessed command (:class:`synth.analysis.assessment.Assessment`): the command, its forward prediction, whether
    it is guaranteed, and its margins, for the terminal."""
    cmd = a.command
    lines = [f"{problem.path}: {cmd.method}"]
    lines.append(f"  v_c = {_fmt(cmd.v_c)}   v_t = {_fmt(cmd.v_t)}   v_f = {_fmt(cmd.v_f)}")
    lines.append(f"  desired modes: {', '.join(cmd.desired_modes)}")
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
        for sol in cmd.predicted.solutions:
            lines.append(f"    v_o = {_fmt(sol.v_o)} modes {', '.join(sol.modes)} lam_n {_fmt(sol.lam_n)}")
    lines.append(guarantee_line(a))
    if a.margins is not None:
        lines += _margin_lines(a.margins.to_dict())
    elif a.margins_error is not None:
        lines.append(f"  margins: error: {a.margins_error}")
    return "\n".join(lines)


MARGIN_KEYS = ["holds", "unique", "exists", "certified_scale", "mu_interval", "normal_angle", "position",
               "mu_interval_exists", "min_normal_force", "sliding_speed_margin", "stick_friction_margin"]


def margins_table(problem: Problem, out: dict[str, Any]) -> str:
    """The methods' margins side by side (``out``: method -> :meth:`Assessment.to_dict`)."""
    names = list(out)
    w = 30
    lines = [f"{problem.path}", f"  {'':24s}" + "".join(f"{n:>{w}s}" for n in names)]
    cols = [out[n].get("margins") or {} for n in names]
    lines.append(f"  {'v_c':24s}" + "".join(f"{_fmt(out[n]['v_c']) if 'v_c' in out[n] else 'error':>{w}s}"
                                          for n in names))
    for k in MARGIN_KEYS:
        lines.append(f"  {k:24s}" + "".join(f"{_num(c.get(k)) if c else 'error':>{w}s}" for c in cols))
    cs = next((c.get("certified_set") for c in cols if c), None)
    if cs:
        which = "the default set" if cs.get("default") else "the problem's [uncertainty]"
        lines.append(f"  certified scale is of {which}: mu {_num(cs.get('mu'))}, normal angle "
                     f"+-{_num(cs.get('normal_angle'))} rad, position +-{_num(cs.get('position'))}")
    lines.append("  holds: the predicted outcome is unique and in the desired modes; every margin keeps it so "
                 "throughout (docs/margins.md)")
    for n in names:
        if "error" in out[n]:
            lines.append(f"  {n}: {out[n]['error']}")
    return "\n".join(lines)


def simulation_text(problem: Problem, s: dict[str, Any]) -> str:
    """Summary of a simulation."""
    lines = [f"{problem.path}: simulate ({s['method']}): {s['reason']} - {s['message']}",
             f"  steps {s['steps']}, final error {s['final_error']:.3g}, max penetration {s['max_penetration']:.2g} "
             f"({s['max_penetration_relative']:.2g} of the object's size), ambiguous steps {s['ambiguous_steps']}"]
    for m in s["modes"][:12]:
        lines.append(f"  from step {m['step']}: " + ", ".join(f"{c} {mo}" for c, mo in zip(m['contacts'], m['modes'],
                                                                                         strict=True)))
    if len(s["modes"]) > 12:
        lines.append(f"  ... {len(s['modes']) - 12} more mode changes")
    for k in ("trajectory", "picture"):
        if k in s:
            lines.append(f"  {k}: {s[k]}")
    return "\n".join(lines)
