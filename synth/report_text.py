"""Plain-text summaries for the terminal."""

from __future__ import annotations

from typing import Any

from .contact import contact_geometries
from .problem import Problem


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


def command_text(problem: Problem, cmd: Any, m: Any) -> str:
    """A command, its forward prediction and margins, for the terminal."""
    lines = [f"{problem.path}: {cmd.method}"]
    lines.append(f"  v_c = {_fmt(cmd.v_c)}   v_t = {_fmt(cmd.v_t)}   v_f = {_fmt(cmd.v_f)}")
    lines.append(f"  desired modes: {', '.join(cmd.desired_modes)}")
    if cmd.solver is not None:
        s = cmd.solver
        lines.append(f"  solver {s.name}: {s.status}, residuals {s.primal_residual:.2g}/{s.dual_residual:.2g}, "
                     f"{1e6 * s.solve_time:.0f} us")
    if cmd.predicted is not None:
        lines.append(f"  forward model: {cmd.predicted.status}")
        for sol in cmd.predicted.solutions:
            lines.append(f"    v_o = {_fmt(sol.v_o)} modes {', '.join(sol.modes)} lam_n {_fmt(sol.lam_n)}")
    d = m.to_dict()
    lines.append("  margins: " + ", ".join(f"{k} {_num(v)}" for k, v in d.items() if k != "modes"))
    return "\n".join(lines)


def margins_table(problem: Problem, out: dict[str, Any]) -> str:
    """Closed form and QP margins side by side."""
    keys = ["holds", "unique", "min_normal_force", "sliding_speed_margin", "stick_friction_margin", "mu_interval",
            "normal_angle", "position"]
    lines = [f"{problem.path}", f"  {'':24s}{'closed-form':>30s}{'qp':>30s}"]
    cols = []
    for name in ("closed-form", "qp"):
        d = out[name]
        cols.append(d.get("margins", {}) if "error" not in d else {k: "error" for k in keys})
    lines.append(f"  {'v_c':24s}" + "".join(f"{_fmt(out[n]['v_c']) if 'v_c' in out[n] else 'error':>30s}"
                                          for n in ("closed-form", "qp")))
    for k in keys:
        lines.append(f"  {k:24s}" + "".join(f"{_num(c.get(k)):>30s}" for c in cols))
    for name in ("closed-form", "qp"):
        if "error" in out[name]:
            lines.append(f"  {name}: {out[name]['error']}")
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
