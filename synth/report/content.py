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

import math
from collections.abc import Callable

from synth.report.document import Block, Bullets, Cell, Figure, Figures, Heading, Para, Pre, Side, Table
from synth.report.format import _angle, _mark, _modes, _norm, _sub, num, pct, tiny, vec
from synth.report.results import LABELS, SIM_METHODS, CommandInfo, ProblemReport, Report, SimInfo, image_file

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


def _zero(v: float | None) -> bool:
    """A margin that is zero (or rounding noise at zero): highlighted, nothing can go wrong before it fails."""
    return v is not None and abs(float(v)) <= 1e-12


def _margin_cell(c: CommandInfo, name: str, key: str, fmt: str = ".3g") -> Cell:
    if not c.ok:
        return Cell("error", "err", c.error.short() if c.error else "", key)
    if c.margins_error is not None:
        return Cell("error", "err", c.margins_error.short(), key)
    m = c.margins
    if m is None or not m["holds"]:
        return Cell("not guaranteed", "bad zero", "the outcome at the nominal state is not unique and desired", key)
    v = m[name]
    if name == "mu_interval":
        lo, hi = (0.0 if abs(x) < 1e-12 else x for x in v)  # rounding noise of the exact interval
        return Cell(f"[{num(lo, '.2g')}, {num(hi, '.2g')}]", "num zero" if hi - lo <= 1e-12 else "num",
                    "unique and desired throughout", key)
    if v is None:
        return Cell("none", "", "does not apply", key)
    return Cell(num(v, fmt), "num zero" if _zero(v) else "num", "zero: no margin" if _zero(v) else "", key, float(v))


def _sim_cell(p: ProblemReport, method: str, key: str) -> Cell:
    s = p.sims.get(method)
    if s is None:
        return Cell("-", "", "", key)
    if s.error is not None:
        return Cell(f"error: {s.error.kind}", "err", s.error.message, key)
    text = f"{_mark(s.reached_goal)} " + ("" if s.reached_goal else f"{s.reason} ") + num(s.final_error, ".2g")
    return Cell(text, "ok" if s.reached_goal else "bad", s.message, key, s.final_error)


CF, QP, MM = "closed-form", "qp", "max-margin"
SUMMARY_COLUMNS = ["problem", "contacts", "desired modes", "|\u0394v_c|", "relative", "|\u0394v_c|",
                   "motion off v_t"] + [CF, QP] + [CF, QP, MM] + [CF, QP] * 5
SUMMARY_GROUPS = [("", 3), ("qp vs closed-form", 2), ("paper-literal vs closed-form", 2),
                  ("forward model at the start", 2), ("certified scale", 3), ("min normal force", 2),
                  ("\u03bc interval", 2), ("normal-angle tol. [rad]", 2), ("position tol.", 2),
                  ("closed loop: goal, final error", 2)]


def summary_table(report: Report) -> Table:
    """The first table: one row per problem (and, when an engine ran, its agreement per command)."""
    from synth.report import engine as engine_part

    eng = engine_part.engine_name(report.problems)
    columns, groups = list(SUMMARY_COLUMNS), list(SUMMARY_GROUPS)
    if eng is not None:
        columns += [CF, QP]
        groups.append((f"{'MuJoCo' if eng == 'mujoco' else eng.capitalize()} agrees", 2))
    rows: list[list[Cell]] = []
    keys = []
    for p in report.problems:
        keys.append(p.slug)
        name = Cell(p.name, "name wrap", p.path, "problem", link=f"#{p.slug}")
        if p.load_error is not None:
            rows.append([name, Cell(f"error: {p.load_error.short()}", "err", "", "error",
                                    colspan=len(columns) - 1)])
            continue
        if p.error is not None or p.internal_error is not None:
            text = (f"error: {p.error.short()}" if p.error is not None
                    else f"internal error: {(p.internal_error or '').strip().splitlines()[-1]}")
            rows.append([name, Cell(text, "err", "", "error", colspan=len(columns) - 1)])
            continue
        dq, rq = p.qp_difference()
        dl, rl = p.literal_difference()
        ld, lr = p.literal_deviation()
        if p.literal.ok:
            lit = Cell(f"{tiny(dl, '.3g')} ({pct(rl)})", "num wrap", "|v_c(paper-literal) \u2212 v_c(closed-form)|",
                       "literal_dvc", dl)
            dev = Cell(f"{num(ld, '.3g')} ({pct(lr)})", "num wrap" if not math.isnan(ld) else "bad",
                       "max |v_o \u2212 v_t| of the paper-literal command's forward motion", "literal_dev", ld)
        else:
            assert p.literal.error is not None
            lit = Cell(f"error: {p.literal.error.kind}", "err", p.literal.error.message, "literal_dvc")
            dev = Cell("-", "", "", "literal_dev")
        diff = (Cell(tiny(dq, ".3g"), "num", "", "dvc_abs", dq) if not math.isnan(dq)
                else Cell("-", "err" if not (p.qp.ok and p.closed_form.ok) else "", "", "dvc_abs"))
        modes = (Cell(_modes(p.desired_modes), "wrap", "", "modes") if p.desired_error is None
                 else Cell(f"error: {p.desired_error.kind}", "err", p.desired_error.message, "modes"))
        row = [name, Cell(", ".join(p.contact_labels) or "none", "wrap", "; ".join(p.contacts), "contacts"), modes,
               diff, Cell(pct(rq), "num", "", "dvc_rel", rq if not math.isnan(rq) else None), lit, dev,
               _forward_cell(p.closed_form, "forward_cf"), _forward_cell(p.qp, "forward_qp")]
        row += [_margin_cell(c, "certified_scale", f"scale_{k}") for c, k in
                ((p.closed_form, "cf"), (p.qp, "qp"), (p.max_margin, "mm"))]
        for name_, key in (("min_normal_force", "fn"), ("mu_interval", "mu"), ("normal_angle_rad", "angle"),
                           ("position", "position")):
            row += [_margin_cell(p.closed_form, name_, f"{key}_cf"), _margin_cell(p.qp, name_, f"{key}_qp")]
        row += [_sim_cell(p, "closed-form", "sim_cf"), _sim_cell(p, "qp", "sim_qp")]
        if eng is not None:
            row += engine_part.summary_cells(p, (CF, QP))
        rows.append(row)
    return Table(columns, rows, groups, id="summary", cls="summary", row_keys=keys)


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
                                           f"mu {u['mu']}, normal angle \u00b1{num(u['normal_angle_rad'], 'g')} rad, "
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
    blocks: list[Block] = [Heading(3, "Commands: closed-form and qp", f"{p.slug}-commands")]
    rows = []
    for q in ("v_c", "v_t", "v_f"):
        a, b = getattr(cf, q), getattr(qp, q)
        rows.append([Cell(q), Cell(vec(a), "vec"), Cell(vec(b), "vec"), Cell(vec(_sub(b, a), "+.3g"), "vec")])
    dq, rq = p.qp_difference()
    rows.append([Cell("|v_c|"), Cell(num(_norm(cf.v_c)) if cf.v_c else "-", "num"),
                 Cell(num(_norm(qp.v_c)) if qp.v_c else "-", "num"),
                 Cell(f"|\u0394v_c| = {tiny(dq, '.4g')} ({pct(rq)})", "num", "", "dvc_abs", dq)])
    blocks.append(Table(["", CF, QP, "qp \u2212 closed-form"], rows, cls="cmp"))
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
    blocks.append(Table(["", "paper-literal", "closed-form (corrected)", "paper-literal \u2212 closed-form"], rows,
                        cls="cmp"))
    blocks += _errors_of(cf)
    dl, rl = p.literal_difference()
    ld, lr = p.literal_deviation()
    items = [f"|\u0394v_c| = {tiny(dl, '.4g')} ({pct(rl)} of the corrected command)"]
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
        kept = ("\u2713 the desired modes are kept" if lit.guaranteed else
                "\u2717 the desired modes are one of several possible outcomes (not guaranteed)" if lit.desired_ok
                else "\u2717 the desired modes are lost")
        items.append(f"modes: {' or '.join(got)} (desired {_modes(p.desired_modes)}) {kept}")
    elif lit.status:
        items.append(f"forward model: {lit.status} (no quasi-static motion)")
    blocks.append(Bullets(items))
    return blocks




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
                         Cell(f"{c.status} {_mark(c.guaranteed)}" if j == 0 else "",
                              "ok" if c.guaranteed else "bad"),
                         Cell(_modes(s.modes) + tags), Cell(vec(s.v_o), "vec"), Cell(vec(s.lam_n), "vec"),
                         Cell(vec(s.lam_t), "vec"), Cell(num(s.deviation, ".3g"), "num")])
    blocks.append(Table(["command", "status", "modes", "v_o", "\u03bb_n", "\u03bb_t", "|v_o \u2212 v_t|"], rows,
                        cls="fwd"))
    return blocks


MARGIN_ROWS = [("holds", "guaranteed (unique, desired modes)"), ("exists", "desired solution exists"),
               ("unique", "outcome unique"), ("certified_scale", "certified scale of the uncertainty set"),
               ("mu_interval", "\u03bc interval (guaranteed)"), ("normal_angle_rad", "normal-angle tolerance [rad]"),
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
        if v[0] is None or v[1] is None:
            return Cell("none (not guaranteed)" if key == "mu_interval" else "none (no desired solution)", "num zero")
        return Cell(f"[{num(v[0], '.4g')}, {num(v[1], '.4g')}]", "num zero" if v[1] - v[0] <= 1e-12 else "num")
    if v is None:
        return Cell({"stick_friction_margin": "none (no contact sticks)",
                     "sliding_speed_margin": "none (no contact slides)"}.get(key, "-"))
    return Cell(num(v, ".4g"), "num zero" if _zero(v) else "num", "", key, float(v))


def _margins_blocks(p: ProblemReport) -> list[Block]:
    cmds = (p.closed_form, p.qp, p.max_margin)
    rows = [[Cell(label)] + [_margin_value(c, key) for c in cmds] for key, label in MARGIN_ROWS]
    cs = next((c.margins["certified_set"] for c in cmds if c.margins), None)
    which = ""
    if cs is not None:
        which = (" The certified scale is of " + ("the default set" if cs["default"] else "the problem's [uncertainty]")
                 + f" (\u03bc {cs['mu']}, normal angle \u00b1{num(cs['normal_angle_rad'], 'g')} rad, position "
                 f"\u00b1{num(cs['position'], 'g')}): the largest s such that every plant in s times it has a unique "
                 "outcome in the desired modes.")
    blocks: list[Block] = [
        Heading(3, "Margins", f"{p.slug}-margins"),
        Table(["margin", CF, QP, MM], rows, cls="cmp"),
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
    if sm <= sq * 1.05 + 1e-12:  # the sampled scales differ by a few percent between equally good commands
        return ""
    speed = float(p.command.get("speed", 1.0)) if p.command else 1.0
    if mm.deviation > q.deviation + 1e-3 * speed:
        return (f"The tracking QP trades margin for tracking: it certifies {num(sq, '.3g')} of the uncertainty set, "
                f"the max-margin command {num(sm, '.3g')} within the same push budget, by moving "
                f"{num(mm.deviation, '.3g')} off the desired motion v_t (the QP: {num(q.deviation, '.3g')}).")
    return (f"The max-margin command certifies {num(sm, '.3g')} of the uncertainty set, the tracking QP "
            f"{num(sq, '.3g')}, at the same tracking of v_t (within {num(1e-3 * speed, '.1g')}): a different split "
            "of the contact forces within the push budget, not a trade against tracking.")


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
    blocks.append(Table(["", CF, QP], rows, cls="cmp"))
    qs = p.sims.get("qp")
    blocks.append(Para("Both runs recompute their command at every control step from the measured pose; the "
                       "forward model with every detected contact is the plant (pessimistic rule: of several "
                       "outcomes, the slowest)." + (" The QP is synthesized over the uncertainty set at every "
                                                     "step, as in the tables above." if qs and qs.robust else ""),
                       "note"))
    figs = [Figure(p.images[f"sim-{m}"], f"img/{image_file(p, f'sim-{m}')}",
                   f"closed loop, {LABELS[m]}: the object along its path, the goal (dashed) and the contact forces")
            for m in SIM_METHODS if f"sim-{m}" in p.images]
    if figs:
        blocks.append(Figures(figs))
    times = [Figure(p.images[f"time-{m}"], f"img/{image_file(p, f'time-{m}')}",
                    f"closed loop, {LABELS[m]}, against time: commanded vs actual velocity, contact forces and modes")
             for m in SIM_METHODS if f"time-{m}" in p.images]
    if times:
        blocks.append(Figures(times))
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
    from synth.report.engine import section_blocks

    blocks += section_blocks(p)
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
        Para("Methods: closed-form (the paper's Props. 5-8, errata corrected), qp (the command QP, robust over the "
             "file's [uncertainty]; the default of synth command, simulate and task), max-margin (the largest "
             "certified uncertainty scale within the push budget), paper-literal (the closed form exactly as "
             "printed). Contacts: type A is an edge of the mobile object against a vertex of a fixed object, type B "
             "a vertex of the mobile object against an edge of a fixed object; a label such as B v0|f0.e2 reads the "
             "type, the mobile feature (v vertex, e edge, and its index), then after '|' the fixed polygon f0 and its "
             "feature.", "note"),
        Para("|\u0394v_c| in length/s; differences below 1e-12 are rounding and read < 1e-12. Forward model: the "
             "status of the predicted outcome at the start, \u2713 only when it is unique and in the desired modes "
             "(a guarantee; an ambiguous outcome never is). Margins are guarantees for the desired modes; a zero "
             "margin is highlighted; the certified scale is the largest multiple of the uncertainty set (the default "
             "set without [uncertainty]) over which the outcome stays guaranteed. Closed loop: \u2713 when the goal "
             "is reached, and the final distance |p \u2212 p2| in (x, y, q). "
             f"Friction intervals are searched up to \u03bc = {MU_MAX:g}.", "note"),
    ]
    obs = observations(report)
    if obs:
        blocks += [Heading(2, "Observations", "observations"), Bullets(obs)]
    for p in report.problems:
        blocks += problem_section(p)
    return blocks


# Markdown -------------------------------------------------------------------------------------








__all__ = ["document", "observations", "problem_section", "summary_table"]
