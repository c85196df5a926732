"""The controller: the command for a problem's contact situation at a measured pose, at servo rate.

:class:`Controller` is built once from a problem; each :meth:`Controller.command` then computes, from a pose,

1. the contact geometry of the problem's contacts at that pose (``n``, ``r``, ``n'``, ``v_f`` per contact, with
   ``B^-1`` computed once per controller),
2. the command: the closed form (Props. 5-8, :func:`synth.commands.closed_form.closed_form_from_state`), the nominal
   QP (:func:`synth.commands.qp.tracking.synthesize_from_state`, KKT-checked), or the robust QP over the uncertainty
   set with graceful degradation (:func:`synth.commands.degrade.degraded_command`: the largest fraction of the set
   that can be met, the previous call's fraction as a hint),
3. optionally (``predict=True``) the forward check: every quasi-static outcome of the command at that contact
   state (:func:`synth.forward.predict`), in ``Command.predicted``.

It is the one hot path of synth: :func:`synth.simulate`, tasks, sweeps and the comparison report all compute their
commands through it.

**Hold policy** (``resynthesize=k > 1``, robust QP only; default 1: a new robust QP at every call). A planner
slower than the servo loop re-plans every few periods. With ``k > 1`` the controller re-synthesizes the robust QP
at the first call, every ``k``-th call, and whenever the situation changes: another number of contacts, other
desired modes at the pose, or a held command whose nominal forward outcome (at the model's state at the pose) is
not exactly the desired modes. In between it holds the robust command's contact-maintaining part
``v_f = v_c - v_t`` and adds it to the desired motion ``v_t`` of the current pose (Props. 5 and 7), as the closed
form does with its own ``v_f``. ``Command.details["held"]`` counts the calls since the last synthesis.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from synth._types import Array
from synth.checks import check_choice, check_count, check_instance, check_number, show
from synth.commands.closed_form import closed_form_from_state, closed_form_scalars
from synth.commands.result import Command
from synth.errors import IllPosedError, InputError
from synth.forward import predict as forward_predict
from synth.geometry.contact import ContactScalars, _basic_contact
from synth.geometry.desired import desired_modes, desired_velocity_floats
from synth.geometry.state import ContactState
from synth.model.kinds import KINDS
from synth.model.problem import ContactSpec, Pose, Problem, Uncertainty, check_pose, check_problem, check_specs

_tuple_new = tuple.__new__

#: The methods of :class:`Controller`.
METHODS = ("closed-form", "qp")


class Controller:
    """The command of a problem's contact situation at a measured pose (see the module docstring).

    Parameters
    ----------
    problem : Problem
        The controller's model: polygons, contacts to maintain, damping ``B``, goal, ``[command]`` and
        ``[uncertainty]``.
    method : {"closed-form", "qp"}
        The closed form of Props. 5-8 or the command QP.
    robust : bool or None
        With ``method="qp"``: synthesize over the uncertainty set (``True``) or nominally (``False``); ``None``
        (default): robust when the problem has ``[uncertainty]`` (or ``uncertainty`` is given). The closed form
        is never robust (``robust=True`` with it is an error).
    solver : str, optional
        QP backend (default daqp).
    uncertainty : Uncertainty, optional
        The set of the robust QP (default: the problem's ``[uncertainty]``).
    contacts : tuple of ContactSpec, optional
        The contacts to maintain (default: the problem's); one or two.
    tol : float, optional
        Goal distance below which a command is ill-posed [length] (default: the problem's ``tol``).
    resynthesize : int
        With the robust QP: re-synthesize every ``resynthesize`` calls and when the situation changes, holding
        the robust correction in between (the hold policy of the module docstring); 1 (default): every call.

    Raises
    ------
    InputError
        A bad argument (named, with what would be valid).
    IllPosedError
        Not one or two contacts to maintain.
    """

    def __init__(self, problem: Problem, method: str = "closed-form", robust: bool | None = None,
                 solver: str | None = None, *, uncertainty: Uncertainty | None = None,
                 contacts: tuple[ContactSpec, ...] | None = None, tol: float | None = None,
                 resynthesize: int = 1) -> None:
        check_problem(problem)
        check_choice(method, METHODS, "method")
        if robust is not None and not isinstance(robust, bool):
            raise InputError(f"robust = {show(robust)}; valid: None (robust when the problem has [uncertainty]), "
                             "True or False")
        if solver is not None and not isinstance(solver, str):
            raise InputError(f"solver = {show(solver)}; valid: None (the default backend) or a backend name")
        if uncertainty is not None:
            check_instance(uncertainty, Uncertainty, "uncertainty")
        specs = problem.contacts if contacts is None else check_specs(problem, contacts)
        if not 1 <= len(specs) <= 2:
            raise IllPosedError(f"{problem.path}: the {method} command needs one or two contacts, this situation "
                                f"has {len(specs)}")
        if tol is not None:
            check_number(tol, "tol", 0.0, lo_open=True, why="a length")
        self.resynthesize = check_count(resynthesize, "resynthesize", 1)
        unc = problem.uncertainty if uncertainty is None else uncertainty
        if method == "closed-form":
            if robust:
                raise InputError("robust=True needs method='qp': the closed form is not synthesized over an "
                                 "uncertainty set")
            unc = None
        elif robust and unc is None:
            raise InputError(f"robust=True needs an uncertainty set: {problem.path} has no [uncertainty] and no "
                             "uncertainty was given")
        elif robust is False:
            unc = None  # robust=None: robust exactly when there is a set
        self.problem = problem
        self.method = method
        self.solver = solver
        self.uncertainty: Uncertainty | None = unc
        self.contacts: tuple[ContactSpec, ...] = tuple(specs)
        self.tol = problem.tol if tol is None else float(tol)
        #: ``B^-1``, computed once.
        self.W: Array = np.asarray(np.linalg.inv(problem.damping), dtype=float)
        self._p2 = problem.p2
        self._p2t = (float(self._p2[0]), float(self._p2[1]), float(self._p2[2]))
        self._feat = [(problem.fixed[c.fixed], c.type, c.mobile_index, c.fixed_index, c.mu) for c in self.contacts]
        #: Per contact: the kind's plain-float geometry, its features and ``mu`` (for :meth:`scalars`).
        self._floats = [(KINDS[c.type].floats, problem.fixed[c.fixed], c.mobile_index, c.fixed_index, float(c.mu))
                        for c in self.contacts]
        #: The plain-float path of :meth:`command`: "closed-form", "qp" (the nominal QP with the default solver) or
        #: None (the robust QP, or a backend asked for by name: through :meth:`command_at`).
        self._fast: str | None = "closed-form" if method == "closed-form" else (
            "qp" if unc is None and solver is None else None)
        if self._fast == "qp":
            from synth.commands.qp import fast_nominal as fn

            c = problem.command
            if len(specs) == 1:
                self._units: Any = fn.nominal_units(problem.damping, self.W, c.speed, c.push)
                self._nominal: Any = fn.nominal_command_scalars
            else:
                self._units = fn.two_contact_units(problem.damping, self.W, c.speed, c.push)
                self._nominal = fn.two_contact_command_scalars
        self.reset()

    @property
    def robust(self) -> bool:
        """Whether the commands are robust QPs."""
        return self.uncertainty is not None

    def reset(self) -> None:
        """Forget the per-run state (the degradation hint and the held robust command), e.g. before a new run."""
        self.last_scale: float | None = None
        self._held: tuple[tuple[str, ...], Array, Command] | None = None
        self._since = 0

    # -----------------------------------------------------------------------------------------

    def state(self, pose: Pose) -> ContactState:
        """The contact state of the controller's contacts at ``pose`` (``B^-1`` shared)."""
        if type(pose) is not Pose or not math.isfinite(pose.x + pose.y + pose.phi):
            check_pose(pose)
        pr = self.problem
        mob, rho = pr.mobile, pr.rho
        gs = tuple(_basic_contact(mob, f, kind, mi, fi, pose, rho, mu) for f, kind, mi, fi, mu in self._feat)
        return ContactState.with_inverse(gs, pr.damping, pose, rho, self.W)

    def scalars(self, pose: Pose) -> tuple[ContactScalars, ...]:
        """The controller's contacts at ``pose`` as plain floats: the :attr:`ContactGeometry.scalars
        <synth.geometry.contact.ContactGeometry.scalars>` of :meth:`state`'s contacts (the same floats), without the
        numpy geometry (the control-rate path of the closed form)."""
        if type(pose) is not Pose or not math.isfinite(pose.x + pose.y + pose.phi):
            check_pose(pose)
        x, y, phi = pose.x, pose.y, pose.phi
        mob, rho = self.problem.mobile, float(self.problem.rho)
        out = []
        for floats, fixed, mi, fi, mu in self._floats:
            nx, ny, _, cx, cy, _, _, _, _ = floats(mob, fixed, mi, fi, x, y, phi)
            rx, ry = x - cx, y - cy
            out.append(_tuple_new(ContactScalars, (nx, ny, rx, ry, cx, cy, rho, mu, nx * ry - ny * rx,
                                                   nx * rx + ny * ry)))
        return tuple(out)

    def command(self, pose: Pose, predict: bool = True) -> Command:
        """The command at a measured ``pose``: geometry, command and (``predict``) the forward check there.

        The closed form without the forward check works on plain floats (:meth:`scalars`,
        :func:`synth.commands.closed_form.closed_form_scalars`): the same command, bit for bit, as
        ``command_at(state(pose))``.

        Raises
        ------
        IllPosedError, InfeasibleError, SolverError
            As the method's synthesizer (e.g. at the goal, or when not even the nominal QP exists).
        """
        if self._fast is not None:
            if not predict and self._fast == "closed-form":
                cmd = self.problem.command
                return closed_form_scalars(self.scalars(pose), (pose.x, pose.y, self.problem.rho * pose.phi),
                                           self._p2t, cmd.speed, cmd.push, cmd.beta, tol=self.tol)
            if self._fast == "qp":
                c = self._nominal_floats(pose)
                if c is not None:
                    if predict:
                        c = Command(c.method, c.v_c, c.v_t, c.v_f, c.desired_modes,
                                    forward_predict(self.state(pose), c.v_c), c.solver, c.details)
                    return c
        return self.command_at(self.state(pose), predict=predict)

    def _nominal_floats(self, pose: Pose) -> Command | None:
        """The nominal QP command at ``pose`` on plain floats (:mod:`synth.commands.qp.fast_nominal`), or None
        where the state path must decide (then :meth:`command_at` does)."""
        return self._nominal(self.scalars(pose), (pose.x, pose.y, self.problem.rho * pose.phi), self._p2t,
                             self.problem.command.beta, self._units, tol=self.tol)

    def command_many(self, poses: Iterable[Pose] | Array, predict: bool = True) -> list[Command]:
        """:meth:`command` at each pose of ``poses`` in order (Pose objects, or an array ``(n, 3)`` of
        ``(x, y, phi)``); the degradation hint carries from one pose to the next, as along a trajectory."""
        if isinstance(poses, np.ndarray):
            if poses.ndim != 2 or poses.shape[1] != 3:
                raise InputError(f"poses must be an array of shape (n, 3) of (x, y, phi), got shape {poses.shape}")
            poses = [Pose(float(x), float(y), float(p)) for x, y, p in poses.tolist()]
        return [self.command(p, predict) for p in poses]

    def command_at(self, state: ContactState, predict: bool = True) -> Command:
        """The command at a prepared contact state of the controller's contacts (what :meth:`command` does after
        the geometry); ``predict``: attach the forward check at ``state``."""
        cmd = self.problem.command
        if self.method == "closed-form":
            return closed_form_from_state(state, self._p2, cmd.speed, cmd.push, cmd.beta, tol=self.tol,
                                          predict=predict)
        from synth.commands.qp.tracking import synthesize_from_state

        if self.uncertainty is None:
            return synthesize_from_state(state, self._p2, speed=cmd.speed, push=cmd.push, beta=cmd.beta,
                                         solver=self.solver, tol=self.tol, predict=predict)
        if self.resynthesize > 1:
            held = self._held_command(state, predict)
            if held is not None:
                return held
        from synth.commands.degrade import degraded_command

        c = degraded_command(state, self._p2, speed=cmd.speed, push=cmd.push, beta=cmd.beta,
                             uncertainty=self.uncertainty, solver=self.solver, tol=self.tol, predict=predict,
                             hint=self.last_scale)
        self.last_scale = c.details["set_scale"]
        if self.resynthesize > 1:
            self._held = (c.desired_modes, np.asarray(c.v_f, dtype=float), c)
            self._since = 0
        return c

    def _held_command(self, state: ContactState, predict: bool) -> Command | None:
        """The held robust correction added to the desired motion at ``state``, or None when it is time to
        re-synthesize (the hold policy of the module docstring)."""
        if self._held is None:
            return None
        self._since += 1
        if self._since >= self.resynthesize:
            return None
        modes0, v_f, c0 = self._held
        if len(modes0) != len(state.contacts):
            return None
        pose = state.pose
        p2 = self._p2
        v_tt = desired_velocity_floats(state.contacts, (pose.x, pose.y, state.rho * pose.phi),
                                       (float(p2[0]), float(p2[1]), float(p2[2])), self.problem.command.speed,
                                       tol=self.tol)
        modes = desired_modes(state.contacts, v_tt)
        if modes != modes0:
            return None
        v_t = np.array(v_tt)
        v_c = v_t + v_f
        pred = forward_predict(state, v_c)
        if pred.status != "unique" or tuple(pred.solutions[0].modes) != modes:
            return None
        details: dict[str, Any] = dict(c0.details)
        details["held"] = self._since
        return Command(c0.method, v_c, v_t, v_f.copy(), modes, pred if predict else None, c0.solver, details)
