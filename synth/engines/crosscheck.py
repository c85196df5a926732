"""Cross-check synth's predictions on an engine: open loop over the first 5 % of the motion, and closed loop.

**Open loop.** The body starts at rest at the start pose and the engine runs synth's command ``v_c`` (computed
at the start) unchanged for 5 % of the motion time ``|p2 - p1| / speed``. The first ``SETTLE`` velocity and
contact time constants are left out (the start from rest is a transient the quasi-static model does not
describe: ``20 * 5e-4 T``, at most a fifth of the window); over the rest, the window, the engine's mean velocity
``v_bar = (p(t1) - p(t0)) / (t1 - t0)`` is compared with synth's prediction ``predict(contact_state(problem,
pose_mid), v_c)`` at the pose the engine reached at mid-window (the velocity of a motion whose contact geometry
changes is, to second order, its velocity at the middle of the window).

- ``angle_deg``: the angle between ``v_bar`` and the predicted ``v_o`` in ``(x, y, q)`` [deg]; ``speed_ratio``:
  ``|v_bar| / |v_o|``;
- the engine's modes, from ``v_bar`` (single steps chatter, window means do not), per contact at the mid-window
  pose: ``separate`` when the normal speed ``n'.v_bar`` exceeds ``MODE_TOL |v_c|``, else ``stick`` when the
  sliding speed ``|v_f.v_bar|`` is at most ``MODE_TOL |v_c|``, else ``slide+`` / ``slide-`` by its sign;
- agreement: equal modes, ``angle_deg <= MAX_ANGLE_DEG``, ``|speed_ratio - 1| <= MAX_SPEED_ERROR``; against a
  predicted jam (``v_o = 0``): ``|v_bar| <= MODE_TOL |v_c|``;
- an ambiguous prediction (several motions) is compared with the branch nearest the engine's velocity and
  reported as "the engine took branch k", never as a failure: the rigid model admits that motion.

**Closed loop** (``mode="closed"``, in addition to the open loop): :func:`synth.engines.runs.run_problem`, with
synth re-planning every control period from the engine's pose, as :func:`synth.simulate` does on the rigid model.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from synth.analysis.simulation import simulate
from synth.engines.runs import EngineRun, command_at, make_plant, run_problem
from synth.engines.world import problem_settings, world_of
from synth.forward import predict
from synth.geometry.contact import contact_geometry
from synth.geometry.state import contact_state
from synth.model.problem import Pose, Problem, Uncertainty

Array = NDArray[np.float64]

#: The open-loop run covers this fraction of the motion time ``|p2 - p1| / speed``.
OPEN_LOOP_FRACTION = 0.05
#: Time constants (velocity transient ``m / lambda_min(B)`` and contact time constant) left out at the start.
SETTLE = 20
#: Mode threshold: normal and sliding speeds at most this fraction of ``|v_c|`` count as zero.
MODE_TOL = 1e-2
#: Agreement: largest angle [deg] and relative speed error.
MAX_ANGLE_DEG = 0.5
MAX_SPEED_ERROR = 0.02

METHODS = ("closed-form", "qp")
MODES = ("open", "closed")


@dataclass
class OpenLoop:
    """The open-loop comparison (see the module docstring).

    Attributes
    ----------
    v_c : array (3,)
        The command [length/s].
    window : (float, float)
        ``(t0, t1)`` [s].
    pose_mid : Pose
        The engine's pose at mid-window.
    v_engine, v_predicted : array (3,)
        The engine's mean velocity and the predicted one (the branch taken) [length/s].
    status : str
        The prediction's status: ``unique``, ``ambiguous`` or ``none``.
    branch : int or None
        1-based index of the predicted solution compared with (the one nearest the engine's velocity).
    branches : list of list of str
        The modes of every predicted solution.
    angle_deg, speed_ratio : float or None
        None against a predicted jam.
    modes_engine, modes_predicted : list of str
    agree : bool
    note : str
        In words; for an ambiguous prediction "the engine took branch k (modes) of n".
    engine_steps : int
    wall_time : float
    """

    v_c: Array
    window: tuple[float, float]
    pose_mid: Pose
    v_engine: Array
    v_predicted: Array
    status: str
    branch: int | None
    branches: list[list[str]]
    angle_deg: float | None
    speed_ratio: float | None
    modes_engine: list[str]
    modes_predicted: list[str]
    agree: bool
    note: str
    engine_steps: int
    wall_time: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"agree": self.agree, "angle_deg": self.angle_deg, "speed_ratio": self.speed_ratio,
                "modes_engine": self.modes_engine, "modes_predicted": self.modes_predicted,
                "status": self.status, "branch": self.branch, "branches": self.branches, "note": self.note,
                "v_c": [float(x) for x in self.v_c], "v_engine": [float(x) for x in self.v_engine],
                "v_predicted": [float(x) for x in self.v_predicted], "window": list(self.window),
                "pose_mid": [self.pose_mid.x, self.pose_mid.y, self.pose_mid.phi],
                "engine_steps": self.engine_steps, "wall_time": self.wall_time}


@dataclass
class CrossCheck:
    """The result of :func:`crosscheck`: the open-loop comparison and, with ``mode="closed"``, the closed-loop
    run next to synth's own simulation of it."""

    problem: Problem
    method: str
    engine: str
    engine_version: str
    settings: dict[str, float]
    open_loop: OpenLoop
    closed_loop: EngineRun | None = None
    synth_reached_goal: bool | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def agree(self) -> bool:
        """The open loop agrees, and the closed loop (if run) reaches the goal whenever synth's own simulation does."""
        ok = self.open_loop.agree
        if self.closed_loop is not None and self.synth_reached_goal:
            ok = ok and self.closed_loop.reached_goal
        return ok

    def to_dict(self) -> dict[str, Any]:
        """The JSON document of one run (``synth crosscheck --json``)."""
        closed = None
        if self.closed_loop is not None:
            closed = {**self.closed_loop.summary(), "synth_reached_goal": self.synth_reached_goal}
        return {"problem": self.problem.name, "path": self.problem.path, "method": self.method,
                "engine": self.engine, "engine_version": self.engine_version, "agree": self.agree,
                "settings": self.settings, "open_loop": self.open_loop.to_dict(), "closed_loop": closed}


def _angle_deg(a: Array, b: Array) -> float:
    """Angle between two non-zero vectors [deg], accurate for small angles (``atan2(|a x b|, a . b)``)."""
    return math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))


def engine_modes(problem: Problem, pose: Pose, v: Array, v_c_norm: float) -> list[str]:
    """Each contact's mode from the mean velocity ``v`` at ``pose`` (thresholds of the module docstring)."""
    out = []
    tol = MODE_TOL * v_c_norm
    for spec in problem.contacts:
        g = contact_geometry(problem, spec, pose)
        normal, slide = float(g.n_prime @ v), float(g.v_f @ v)
        out.append("separate" if normal > tol else "stick" if abs(slide) <= tol else
                   "slide+" if slide > 0 else "slide-")
    return out


def open_loop(plant: Any, problem: Problem, v_c: Array) -> OpenLoop:
    """Run ``v_c`` unchanged from rest at the start and compare (see the module docstring)."""
    t_wall = time.perf_counter()
    s = plant.world.settings
    h = plant.timestep
    motion_time = float(np.linalg.norm(problem.p2 - problem.p1)) / problem.command.speed
    n_total = max(4, int(round(OPEN_LOOP_FRACTION * motion_time / h)))
    lam_min = float(np.linalg.eigvalsh(problem.damping)[0])
    n_skip = min(n_total // 2, int(math.ceil(SETTLE * max(s.mass / lam_min, s.contact_time) / h)))
    plant.reset(problem.start)
    plant.set_command(v_c)
    plant.step(n_skip)
    t0, p0 = plant.time, plant.pose().generalized(problem.rho)
    half = (n_total - n_skip) // 2
    plant.step(half)
    mid = plant.pose()
    plant.step(n_total - n_skip - half)
    t1, p1 = plant.time, plant.pose().generalized(problem.rho)
    v = (p1 - p0) / (t1 - t0)
    vcn = float(np.linalg.norm(v_c))
    modes_e = engine_modes(problem, mid, v, vcn) if np.all(np.isfinite(v)) else ["?"] * len(problem.contacts)
    pred = predict(contact_state(problem, mid), v_c)
    branches = [list(sol.modes) for sol in pred.solutions]
    if not pred.solutions or not np.all(np.isfinite(v)):
        note = ("the engine's state is not finite" if not np.all(np.isfinite(v)) else
                "synth's forward model has no quasi-static solution at the mid-window pose")
        return OpenLoop(v_c, (t0, t1), mid, v, np.full(3, math.nan), pred.status, None, branches, None, None,
                        modes_e, [], False, note, n_total, time.perf_counter() - t_wall)
    k = int(np.argmin([np.linalg.norm(v - sol.v_o) for sol in pred.solutions]))
    sol = pred.solutions[k]
    vo = np.asarray(sol.v_o, dtype=float)
    modes_p = list(sol.modes)
    if float(np.linalg.norm(vo)) <= 1e-9 * vcn:       # a jam
        angle = ratio = None
        moving_ok = float(np.linalg.norm(v)) <= MODE_TOL * vcn
    else:
        angle = _angle_deg(v, vo)
        ratio = float(np.linalg.norm(v) / np.linalg.norm(vo))
        moving_ok = angle <= MAX_ANGLE_DEG and abs(ratio - 1.0) <= MAX_SPEED_ERROR
    agree = moving_ok and modes_e == modes_p
    n = len(pred.solutions)
    if pred.status == "unique":
        note = "agrees with synth's prediction" if agree else "differs from synth's prediction"
    else:
        note = (f"the engine took branch {k + 1} ({', '.join(modes_p)}) of {n} predicted"
                + ("" if agree else ", but differs from it"))
    return OpenLoop(v_c, (t0, t1), mid, v, vo, pred.status, k + 1, branches, angle, ratio, modes_e, modes_p, agree,
                    note, n_total, time.perf_counter() - t_wall)


def crosscheck(problem: Problem, method: str = "closed-form", mode: str = "open", engine: str = "mujoco", *,
               uncertainty: Uncertainty | None = None) -> CrossCheck:
    """Run synth's command for ``problem`` on an engine and compare with synth's predictions.

    Parameters
    ----------
    problem : Problem
        The problem: its start, goal, contacts and command.
    method : str
        ``"closed-form"`` or ``"qp"`` (the QP nominal unless ``uncertainty`` is given, as in :func:`synth.simulate`).
    mode : str
        ``"open"``: the open-loop check; ``"closed"``: that, and the closed-loop run next to synth's own
        simulation (:func:`synth.simulate` with the same method).
    engine : str
        ``"mujoco"`` or ``"drake"``.
    uncertainty : Uncertainty, optional
        The set of a robust QP.

    Raises
    ------
    synth.engines.EngineUnavailable
        The engine is not installed.
    synth.IllPosedError, synth.InfeasibleError, synth.SolverError
        synth has no command at the start.
    """
    from synth.checks import check_choice, check_instance
    from synth.engines import version
    from synth.model.problem import check_problem

    check_problem(problem)
    check_choice(method, METHODS, "method")
    check_choice(mode, MODES, "mode")
    if uncertainty is not None:
        check_instance(uncertainty, Uncertainty, "uncertainty")
    ver = version(engine)
    settings = problem_settings(problem)
    plant = make_plant(engine, world_of(problem, settings), problem.name or "synth")
    v_c = command_at(problem, method, problem.start, uncertainty)
    ol = open_loop(plant, problem, v_c)
    out = CrossCheck(problem, method, engine, ver, settings.to_dict(), ol)
    if mode == "closed":
        out.closed_loop = run_problem(plant, problem, method, uncertainty=uncertainty)
        out.synth_reached_goal = simulate(problem, method, uncertainty=uncertainty).reached_goal
    return out
