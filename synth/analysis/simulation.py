"""Closed-loop simulation of a compliant motion, judged by the forward model.

At every control step: detect the active contacts from the geometry, compute the command for
the desired contacts (closed form, QP, or a constant ``v_c``), solve the forward model with
*all* active contacts, integrate ``p += v_o dt`` in ``(x, y, q)``, project back onto the
maintained contacts (Newton on their exact gaps) and, if a new contact was hit, shorten the step
to the moment of impact (bisection on the penetration depth).

Ambiguity rule: when the forward model has several solutions, the simulator takes the
*pessimistic* one, the solution with the smallest ``|v_o|`` (a jam, if there is one): a plan
must not rely on the lucky outcome. ``ambiguity="desired"`` takes the solution in the desired
modes when there is one instead. Every ambiguous step is counted in the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from synth._types import Array
from synth.analysis.depth import deepest_inside_floats
from synth.checks import check_choice, check_count, check_instance, check_number, check_vector
from synth.commands.controller import Controller
from synth.errors import IllPosedError, InfeasibleError, InputError, SolverError, SynthError
from synth.forward import predict
from synth.geometry.contact import contact_geometry, gap_and_normal
from synth.geometry.detect import detect_contacts
from synth.geometry.state import ContactState
from synth.io.progress import Progress
from synth.model.polygon import Placement, place
from synth.model.problem import ContactSpec, Pose, Problem, Uncertainty, check_pose, check_problem

#: Most control steps of one simulation (``max_steps``).
MAX_STEPS = 10**8

StopReason = Literal["goal", "contact", "lost-contact", "jammed", "step-limit", "no-solution", "ill-posed"]


@dataclass(frozen=True)
class Step:
    """One control step: time [s], pose, command, motion, active contacts, modes and forces."""

    t: float
    pose: Pose
    v_c: Array
    v_o: Array
    contacts: tuple[str, ...]
    modes: tuple[str, ...]
    lam_n: tuple[float, ...]
    lam_t: tuple[float, ...]
    ambiguous: bool
    penetration: float
    #: The fraction of the uncertainty set the step's robust command was synthesized for (1: the whole set; 0: the
    #: nominal QP, :mod:`synth.commands.degrade`); None when the command is not a robust QP.
    set_scale: float | None = None


@dataclass
class SimulationResult:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    reason : str
        Why it stopped: ``goal``, ``contact`` (with ``stop_on_contact``), ``lost-contact``,
        ``jammed``, ``step-limit``, ``no-solution`` or ``ill-posed``.
    message : str
        Details.
    steps : list of Step
    final_pose : Pose
    final_error : float
        ``|p - p2|`` in ``(x, y, q)`` at the end [length].
    max_penetration : float
        Largest depth of a vertex inside the other object over the run [length].
    ambiguous_steps : int
    """

    reason: str
    message: str
    steps: list[Step]
    final_pose: Pose
    final_error: float
    max_penetration: float
    ambiguous_steps: int
    method: str
    size: float
    extras: dict[str, Any] = field(default_factory=dict)
    #: The problem simulated (the controller's model): its ``rho``, damping and units label the outputs.
    problem: Problem | None = field(default=None, repr=False, compare=False)

    @property
    def reached_goal(self) -> bool:
        """Whether the run stopped at the goal."""
        return self.reason == "goal"

    def mode_history(self) -> list[tuple[int, tuple[str, ...], tuple[str, ...]]]:
        """Runs of equal (contacts, modes): ``(first step, contacts, modes)``."""
        out: list[tuple[int, tuple[str, ...], tuple[str, ...]]] = []
        for i, s in enumerate(self.steps):
            if not out or out[-1][1:] != (s.contacts, s.modes):
                out.append((i, s.contacts, s.modes))
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the body of ``synth simulate --json``, ``docs/output-format.md``)."""
        return {"method": self.method, "reason": self.reason, "message": self.message,
                "reached_goal": self.reached_goal, "control_steps": len(self.steps),
                "duration_s": float(self.steps[-1].t) if self.steps else 0.0, "final_error": self.final_error,
                "final_pose": self.final_pose.to_dict(), "max_penetration": self.max_penetration,
                "max_penetration_relative": self.max_penetration / self.size,
                "ambiguous_steps": self.ambiguous_steps,
                **self.set_scale_summary(),
                "modes": [{"step": i, "time_s": self.steps[i].t, "contacts": list(c), "modes": list(m)}
                          for i, c, m in self.mode_history()]}

    def summary(self) -> str:
        """A few lines for a person: why it stopped, how close it got, and the mode history."""
        name = "" if self.problem is None else f"{self.problem.name or self.problem.path}: "
        d = self.to_dict()
        lines = [f"{name}simulate ({self.method}): {self.reason} - {self.message}",
                 f"  {d['control_steps']} control steps, {d['duration_s']:.4g} s; final error {self.final_error:.3g}, "
                 f"max penetration {self.max_penetration:.2g} ({d['max_penetration_relative']:.2g} of the object's "
                 f"size), ambiguous steps {self.ambiguous_steps}"]
        if d["robust_steps"]:
            lines.append(f"  robust QP steps {d['robust_steps']}, {d['steps_below_full_set']} of them over less than "
                         f"the whole uncertainty set (smallest fraction {d['min_set_scale']:.3g})")
        for m in d["modes"][:12]:
            lines.append(f"  from step {m['step']} (t = {m['time_s']:.4g} s): "
                         + (", ".join(f"{c} {mo}" for c, mo in zip(m["contacts"], m["modes"], strict=True))
                            or "no contact"))
        if len(d["modes"]) > 12:
            lines.append(f"  ... {len(d['modes']) - 12} more mode changes")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return (f"SimulationResult({self.method!r}, {self.reason!r}, {len(self.steps)} steps, final error "
                f"{self.final_error:.3g})")

    def _repr_html_(self) -> str:
        import html

        return "<pre>" + html.escape(self.summary()) + "</pre>"

    def set_scale_summary(self) -> dict[str, Any]:
        """How much of the uncertainty set the robust commands covered: ``robust_steps`` (steps with a robust QP
        command), ``steps_below_full_set`` (of those, the ones that covered less than the whole set) and
        ``min_set_scale`` (None without robust steps)."""
        scales = [s.set_scale for s in self.steps if s.set_scale is not None]
        return {"robust_steps": len(scales), "steps_below_full_set": sum(1 for x in scales if x < 1.0),
                "min_set_scale": min(scales) if scales else None}

    def rows(self) -> list[dict[str, Any]]:
        """The trajectory, one row per control step, with the columns of :data:`TRAJECTORY_COLUMNS`
        (``docs/output-format.md``): time, pose, commanded and actual velocity (generalized, and as twists in
        {W} and {T}), the contact wrench on the object, and per contact its label, mode and forces."""
        from synth.model.units import twist, wrench

        pr = self._problem()
        rho, B = pr.rho, np.asarray(pr.damping, dtype=float)
        out = []
        for s in self.steps:
            vc, vo = np.asarray(s.v_c, dtype=float), np.asarray(s.v_o, dtype=float)
            cw, co = twist(vc, rho, s.pose.phi, "world"), twist(vc, rho, s.pose.phi, "object")
            ow, oo = twist(vo, rho, s.pose.phi, "world"), twist(vo, rho, s.pose.phi, "object")
            f = wrench(B @ (vo - vc), rho)  # the contact force on the object: B (v_o - v_c), eq. 5
            out.append({"time_s": s.t, "x": s.pose.x, "y": s.pose.y, "phi_rad": s.pose.phi,
                        "vc_x": vc[0], "vc_y": vc[1], "vc_q": vc[2], "vc_omega_rad_s": cw[2],
                        "vc_x_object": co[0], "vc_y_object": co[1],
                        "vo_x": vo[0], "vo_y": vo[1], "vo_q": vo[2], "vo_omega_rad_s": ow[2],
                        "vo_x_object": oo[0], "vo_y_object": oo[1],
                        "wrench_f_x": f[0], "wrench_f_y": f[1], "wrench_tau": f[2],
                        "contacts": list(s.contacts), "modes": list(s.modes), "lam_n": list(s.lam_n),
                        "lam_t": list(s.lam_t), "ambiguous": bool(s.ambiguous), "penetration": s.penetration,
                        "set_scale": s.set_scale})
        return out

    def _problem(self) -> Problem:
        if self.problem is None:
            raise InputError("this SimulationResult does not know its problem (rho, damping, units): it was not made "
                             "by synth.simulate; set result.problem")
        return self.problem

    def table_header(self) -> dict[str, Any]:
        """The header document of the trajectory files (``docs/output-format.md``): schema, units, ``rho``."""
        from synth.io.serialize import document

        pr = self._problem()
        return document("trajectory", {"problem": pr.path, "name": pr.name, "method": self.method,
                                       "reason": self.reason, "rho": pr.rho, "columns": list(TRAJECTORY_COLUMNS),
                                       "list_columns": list(TRAJECTORY_LIST_COLUMNS)}, units=pr.units)

    def write_csv(self, path: str | Path) -> None:
        """The trajectory as CSV (:meth:`rows`; the first line ``# synth {header}`` holds ``rho`` and the units),
        written atomically."""
        from synth.io.outputs import atomic_write
        from synth.io.serialize import csv_text

        atomic_write(path, csv_text(self.table_header(), TRAJECTORY_COLUMNS, self.rows()))

    def write_jsonl(self, path: str | Path) -> None:
        """The trajectory as JSON lines: the header document, then one object per step with the CSV's columns."""
        from synth.io.outputs import atomic_write
        from synth.io.serialize import jsonl_text

        atomic_write(path, jsonl_text(self.table_header(), self.rows()))


#: The columns of a trajectory file, in order (``SimulationResult.rows``).
TRAJECTORY_COLUMNS = ("time_s", "x", "y", "phi_rad", "vc_x", "vc_y", "vc_q", "vc_omega_rad_s", "vc_x_object",
                      "vc_y_object", "vo_x", "vo_y", "vo_q", "vo_omega_rad_s", "vo_x_object", "vo_y_object",
                      "wrench_f_x", "wrench_f_y", "wrench_tau", "contacts", "modes", "lam_n", "lam_t", "ambiguous",
                      "penetration", "set_scale")
#: The columns holding one value per active contact (joined with ``;`` in CSV).
TRAJECTORY_LIST_COLUMNS = ("contacts", "modes", "lam_n", "lam_t")


def penetration_depth(problem: Problem, pose: Pose, placement: Placement | None = None) -> float:
    """Deepest vertex of either object inside the other at ``pose`` (0 when only touching) [length].

    ``placement``: :func:`synth.model.polygon.place` of the polygons at ``pose``, if already computed.
    """
    mob = problem.mobile
    pl = place(mob, problem.fixed, pose.x, pose.y, pose.phi) if placement is None else placement
    # fixed vertices are tested in the mobile polygon's own frame, where its edges are cached (plain floats:
    # synth.analysis.depth, the numbers of synth.model.overlap.deepest_inside)
    worst = deepest_inside_floats(mob, pl.fixed_stacked)
    world = pl.world
    for f in problem.fixed:
        worst = max(worst, deepest_inside_floats(f, world))
    return worst


def _project(problem: Problem, specs: list[ContactSpec], p: Array | tuple[float, float, float]) -> Array:
    """Newton projection of ``p = (x, y, q)`` onto ``g_k = 0`` for the given contacts: minimum-norm
    steps ``dp = -J^T (J J^T)^-1 g`` with ``J`` the rows ``n'_k`` (least squares when ``J J^T`` is
    singular).

    Stops when the gaps are below ``1e-13 size``, or right after a step shorter than ``1e-9 size``:
    the gaps are smooth, so Newton's next residual is of order ``|dp|^2 / size`` (below ``1e-18 size``).
    """
    rho = problem.rho
    size = problem.size
    x, y, q = float(p[0]), float(p[1]), float(p[2])
    for _ in range(8):
        gn = [gap_and_normal(problem, s, x, y, q / rho) for s in specs]
        gaps = [g for g, _ in gn]
        if max(abs(v) for v in gaps) <= 1e-13 * size:
            break
        J = [a for _, a in gn]
        dp: tuple[float, float, float] | None = None
        if len(J) == 1:
            a = J[0]
            s_ = gaps[0] / (a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
            dp = (s_ * a[0], s_ * a[1], s_ * a[2])
        else:
            if len(J) == 2:
                a, b = J
                m11 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
                m12 = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
                m22 = b[0] * b[0] + b[1] * b[1] + b[2] * b[2]
                det = m11 * m22 - m12 * m12
                if det > 1e-12 * m11 * m22:
                    u = (m22 * gaps[0] - m12 * gaps[1]) / det
                    w = (m11 * gaps[1] - m12 * gaps[0]) / det
                    dp = (u * a[0] + w * b[0], u * a[1] + w * b[1], u * a[2] + w * b[2])
            if dp is None:
                d = np.linalg.lstsq(np.array(J), np.array(gaps), rcond=None)[0]
                dp = (float(d[0]), float(d[1]), float(d[2]))
        assert dp is not None
        x, y, q = x - dp[0], y - dp[1], q - dp[2]
        if max(abs(dp[0]), abs(dp[1]), abs(dp[2])) <= 1e-9 * size:
            break
    return np.array((x, y, q))


def simulate(problem: Problem, method: str = "qp", *, v_c: Array | None = None, dt: float | None = None,
             max_steps: int | None = None, goal_tol: float | None = None, solver: str | None = None,
             ambiguity: str = "pessimistic", progress: bool = False, start: Pose | None = None,
             plant: Problem | None = None, uncertainty: Uncertainty | None = None, nominal: bool = False,
             stop_on_contact: bool = False, resynthesize: int = 1) -> SimulationResult:
    """Execute the compliant motion of ``problem`` from its start toward its goal.

    Parameters
    ----------
    problem : Problem
        The problem; its contacts are the desired ones.
    method : str
        ``"qp"`` (default: the QP command, robust over the problem's ``[uncertainty]`` when it has one, as
        ``synth simulate``), ``"closed-form"`` or ``"constant"`` (then ``v_c`` is required).
    v_c : array (3,), optional
        Constant command for ``method="constant"`` [length/s].
    dt : float, optional
        Control period [s]; default ``0.01 * size / speed``.
    max_steps : int, optional
        Default: 20 times the steps needed at full speed, plus 200.
    goal_tol : float, optional
        Stop when ``|p - p2| <= goal_tol`` [length]; default ``1e-3 * size``.
    solver : str, optional
        QP backend for ``method="qp"``.
    progress : bool
        Show a progress bar on stderr for runs over a second.
    ambiguity : str
        ``"pessimistic"`` (default) or ``"desired"``; see the module docstring.
    start : Pose, optional
        Start pose (default the problem's), e.g. a perturbed one for Monte Carlo.
    plant : Problem, optional
        The true world, when it differs from the controller's model ``problem`` (same polygons'
        topology and contact features, perturbed geometry or friction): contacts are detected, the
        forward model solved and the motion integrated in ``plant``, while the commands are computed
        from ``problem`` at the measured pose. Default: ``problem`` itself.
    uncertainty : Uncertainty, optional
        For ``method="qp"``: the uncertainty set the robust QP is synthesized over at every step. Default: the
        problem's ``[uncertainty]`` (nominal commands when it has none).
    nominal : bool
        For ``method="qp"``: ignore the uncertainty set, synthesize the nominal QP (``synth simulate --nominal``).
    stop_on_contact : bool
        Stop (reason ``contact``) at the first control step where a contact other than the desired
        ones is detected, e.g. at the end of a free motion (``problem`` without contacts).
    resynthesize : int
        With ``uncertainty``: re-synthesize the robust QP every ``resynthesize`` steps and when the
        contact situation changes, holding its correction in between (the hold policy of
        :class:`synth.commands.controller.Controller`); 1 (default): at every step.

    The commands come from one :class:`synth.commands.controller.Controller` per run (the
    degradation hint of the robust QP carries from step to step).
    """
    _check_arguments(problem, method, v_c, dt, max_steps, goal_tol, ambiguity, start, plant, uncertainty)
    check_count(resynthesize, "resynthesize", 1)
    uncertainty = None if nominal else (problem.uncertainty if uncertainty is None else uncertainty)
    model = problem
    world = problem if plant is None else plant
    size = problem.size
    cmd = problem.command
    dt = 0.01 * size / cmd.speed if dt is None else dt
    p2 = problem.p2
    pose = problem.start if start is None else start
    p = pose.generalized(problem.rho)
    dist0 = float(np.linalg.norm(p2 - p))
    max_steps = int(20 * dist0 / (cmd.speed * dt)) + 200 if max_steps is None else max_steps
    goal_tol = 1e-3 * size if goal_tol is None else goal_tol
    # the one hot path of the commands: contact geometry of the desired contacts, command, forward check
    ctl: Controller | None = None
    no_controller: IllPosedError | None = None  # e.g. three desired contacts: reported at the first command
    if method != "constant":
        try:
            robust = method == "qp" and uncertainty is not None  # the closed form ignores an uncertainty set
            ctl = Controller(problem, method, robust, solver, uncertainty=uncertainty if robust else None,
                             tol=goal_tol * 1e-3, resynthesize=resynthesize)
        except IllPosedError as exc:
            no_controller = exc
    p2t = p2.tolist()
    desired = list(problem.contacts)
    names_of: dict[tuple[str, int, int, int], str] = {}  # contact key -> its name in Step.contacts
    W_damp: Array = ctl.W if ctl is not None else np.asarray(np.linalg.inv(problem.damping), dtype=float)  # B^-1
    desired_keys = {c.key() for c in desired}
    mu_of = {c.key(): c.mu for c in world.contacts}  # the true friction of each listed contact
    tol = problem.tol
    steps: list[Step] = []
    t = 0.0
    max_pen = 0.0
    n_amb = 0
    reason, message = "step-limit", f"stopped after {max_steps} steps"
    pose = Pose.from_generalized(p, problem.rho)  # as the loop computes it, so that ``placed`` is at that pose
    placed = place(world.mobile, world.fixed, pose.x, pose.y, pose.phi)  # at the pose of the current step
    pen_here = penetration_depth(world, pose, placed)
    max_pen = pen_here
    with Progress(max_steps, f"simulate {problem.name}", enabled=progress) as bar:
        for i in range(max_steps):
            bar.update(i)
            err = math.dist(p2t, p.tolist())
            if err <= goal_tol:
                reason, message = "goal", f"goal reached within {err:.3g} (tolerance {goal_tol:.3g})"
                break
            found = detect_contacts(world.mobile, world.fixed, pose, 10 * tol, world.mu, problem.rho, placement=placed)
            keyed = [(c.key(), c) for c in found]
            found = [c if mu_of.get(k, c.mu) == c.mu else replace(c, mu=mu_of[k]) for k, c in keyed]
            keys = {k for k, _ in keyed}
            if stop_on_contact and keys - desired_keys:
                names = ", ".join(sorted(c.label() for c in found if c.key() not in desired_keys))
                reason, message = "contact", f"new contact(s) {names} at step {i}"
                break
            lost = desired_keys - keys
            if lost:
                names = ", ".join(sorted(c.label() for c in desired if c.key() in lost))
                reason, message = "lost-contact", f"desired contact(s) {names} lost at step {i}"
                break
            active = tuple(found)
            state = ContactState.with_inverse(tuple(contact_geometry(world, c, pose) for c in active),
                                              problem.damping, pose, problem.rho, W_damp)
            # the model's desired contacts are the plant's active ones: the command sees the plant's state (and its
            # forward check is the prediction); else the controller builds its contacts at the measured pose
            sees_plant = ctl is None or (world is model and active == problem.contacts)
            pred = None
            step_scale = None
            try:
                if no_controller is not None:
                    raise no_controller
                if ctl is None:
                    assert v_c is not None
                    u = np.asarray(v_c, dtype=float)
                    dmodes: tuple[str, ...] = ()
                else:
                    # Controller.command: the same command, bit for bit, as command_at(ctl.state(pose)), on the
                    # plain-float path where the method has one
                    c = ctl.command_at(state, predict=True) if sees_plant else ctl.command(pose, predict=False)
                    u, dmodes = c.v_c, c.desired_modes
                    pred = c.predicted
                    step_scale = c.details.get("set_scale")
            except (IllPosedError, InfeasibleError, SolverError) as exc:
                reason, message = "ill-posed", f"no command at step {i}: {exc}"
                break
            if pred is None:
                pred = predict(state, u)
            if not pred.solutions:
                reason, message = "no-solution", f"the forward model has no solution at step {i}"
                break
            sols = list(pred.solutions)
            amb = len(sols) > 1
            n_amb += int(amb)
            sol = min(sols, key=lambda s: math.hypot(*s.v_o)) if amb else sols[0]
            if amb and ambiguity == "desired" and dmodes:
                idx = [active.index(c) if c in active else -1 for c in desired]
                for s in sols:
                    if all(j >= 0 and s.modes[j] == m for j, m in zip(idx, dmodes, strict=True)):
                        sol = s
                        break
            v_o = np.asarray(sol.v_o, dtype=float)
            speed_o = math.hypot(*v_o.tolist())
            h = min(dt, err / max(speed_o, 1e-300))
            labels = tuple(names_of.get(k) or names_of.setdefault(k, c.label()) for k, c in keyed)
            steps.append(Step(t, pose, u, v_o, labels, tuple(sol.modes), tuple(np.asarray(sol.lam_n).tolist()),
                              tuple(np.asarray(sol.lam_t).tolist()), amb, pen_here, step_scale))
            if speed_o <= 1e-9 * cmd.speed:
                reason, message = "jammed", f"the object does not move at step {i} (modes {list(sol.modes)})"
                break
            keep = [c for c, m in zip(active, sol.modes, strict=True) if m != "separate"]

            pl, vl = p.tolist(), v_o.tolist()

            def advance(frac: float, p: list[float] = pl, v_o: list[float] = vl, keep: list[ContactSpec] = keep,
                        h: float = h) -> Array:
                a = frac * h
                q = (p[0] + a * v_o[0], p[1] + a * v_o[1], p[2] + a * v_o[2])
                return _project(world, keep, q) if keep else np.array(q)

            p_new = advance(1.0)
            pose_new = Pose.from_generalized(p_new, problem.rho)
            placed = place(world.mobile, world.fixed, pose_new.x, pose_new.y, pose_new.phi)
            pen = penetration_depth(world, pose_new, placed)
            if pen > 0.5 * tol:
                lo, hi = 0.0, 1.0
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    if penetration_depth(world, Pose.from_generalized(advance(mid), problem.rho)) > 0.5 * tol:
                        hi = mid
                    else:
                        lo = mid
                p_new = advance(lo)
                h *= lo
                pose_new = Pose.from_generalized(p_new, problem.rho)
                placed = place(world.mobile, world.fixed, pose_new.x, pose_new.y, pose_new.phi)
                pen = penetration_depth(world, pose_new, placed)
            max_pen = max(max_pen, pen)
            pen_here = pen
            p, pose = p_new, pose_new  # ``placed`` is at this pose too
            t += h
    final = Pose.from_generalized(p, problem.rho)
    return SimulationResult(reason, message, steps, final, float(np.linalg.norm(p2 - p)), max_pen, n_amb, method,
                            size, problem=problem)


def _check_arguments(problem: Problem, method: str, v_c: Array | None, dt: float | None, max_steps: int | None,
                     goal_tol: float | None, ambiguity: str, start: Pose | None, plant: Problem | None,
                     uncertainty: Uncertainty | None) -> None:
    """The argument checks of :func:`simulate` (InputError naming the argument)."""
    check_problem(problem)
    check_choice(method, ("closed-form", "qp", "constant"), "method")
    if method == "constant" and v_c is None:
        raise InputError("method='constant' needs v_c, the constant command (v_x, v_y, v_q)")
    if v_c is not None:
        check_vector(v_c, "v_c")
    if dt is not None:
        check_number(dt, "dt", 0.0, lo_open=True, why="the control period [s]")
    if max_steps is not None:
        check_count(max_steps, "max_steps", 1, MAX_STEPS)
    if goal_tol is not None:
        check_number(goal_tol, "goal_tol", 0.0, lo_open=True, why="a length")
    check_choice(ambiguity, ("pessimistic", "desired"), "ambiguity")
    if start is not None:
        check_pose(start, "start")
    if plant is not None:
        check_problem(plant, "plant")
    if uncertainty is not None:
        check_instance(uncertainty, Uncertainty, "uncertainty")


def simulate_safely(problem: Problem, method: str, **kw: Any) -> SimulationResult:
    """:func:`simulate`, with synth errors turned into an ``ill-posed`` result."""
    try:
        return simulate(problem, method, **kw)
    except SynthError as exc:
        return SimulationResult("ill-posed", str(exc), [], problem.start, math.nan, 0.0, 0, method, problem.size,
                                problem=problem)
