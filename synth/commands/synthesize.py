"""``synthesize(problem)``: the QP command of a problem, by objective.

``objective="tracking"`` (the default) is the command QP of :mod:`synth.commands.qp.tracking`: it follows the
desired motion and meets minimum normal-force and sliding-speed margins over the uncertainty set;
``objective="max-margin"`` is :func:`synth.commands.max_margin.max_margin_command`: the command with the largest
certified uncertainty scale within the push budget.
"""

from __future__ import annotations

from synth.checks import check_number
from synth.commands.max_margin import max_margin_command
from synth.commands.qp.tracking import synthesize_from_state
from synth.commands.result import Command
from synth.errors import IllPosedError, InputError
from synth.geometry.state import contact_state
from synth.model.problem import ContactSpec, Pose, Problem

#: The objectives of :func:`synthesize`.
OBJECTIVES = ("tracking", "max-margin")


def synthesize(problem: Problem, solver: str | None = None, *, nominal: bool = False,
               maximize_margin: bool | None = None,
               pose: Pose | None = None, contacts: tuple[ContactSpec, ...] | None = None, force_weight: float = 0.1,
               force_margin: float = 0.2, slide_margin: float = 0.2, predict: bool = True,
               require_unique: bool = True, objective: str = "tracking") -> Command:
    """The QP command for ``problem`` at ``pose`` (default: the start).

    Parameters
    ----------
    problem : Problem
        The problem (contacts, damping, command, uncertainty).
    solver : str, optional
        qpsolvers backend name (default ``"daqp"``).
    nominal : bool
        Ignore ``[uncertainty]``.
    maximize_margin : bool or None
        Choose the force split and push to maximize the smallest normal force and exclude jamming
        (two contacts). ``None`` (default): on for two contacts under uncertainty, and for two
        nominal contacts whose plain command has an ambiguous forward outcome (it could also jam);
        ``False``: never (the plain QP, equal to the closed form for ``B = b I``).
    force_weight : float
        Weight of the force targets against velocity tracking.
    force_margin : float
        Under uncertainty, minimum normal force as a fraction of its target.
    slide_margin : float
        Under uncertainty, minimum sliding speed in the intended sense as a fraction of the nominal one.
    require_unique : bool
        With margin maximization, raise when the forward outcome cannot be made unique.
    pose : Pose, optional
        Configuration (default: the start).
    contacts : tuple of ContactSpec, optional
        Contacts to maintain (default: the problem's).
    predict : bool
        Attach the forward-model outcome.
    objective : {"tracking", "max-margin"}
        ``"tracking"`` (default): the QP above, which follows the desired motion and meets its margins.
        ``"max-margin"``: the command with the largest certified uncertainty scale within the push budget
        (:func:`synth.commands.max_margin.max_margin_command`; slower: seconds), over ``[uncertainty]`` or the
        default set.

    Returns
    -------
    Command
        ``method == "qp"`` (``"max-margin"`` for that objective), with the solver's status and residuals
        and the forward prediction.

    Raises
    ------
    IllPosedError, InfeasibleError, SolverError
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    state = contact_state(problem, pose, contacts)
    check_number(force_weight, "force_weight", 0.0, lo_open=True)
    check_number(force_margin, "force_margin", 0.0, 1.0, why="a fraction of the target normal force")
    check_number(slide_margin, "slide_margin", 0.0, 1.0, why="a fraction of the nominal sliding speed")
    if not 1 <= len(state.contacts) <= 2:
        raise IllPosedError(f"{problem.path}: the synthesizer needs one or two contacts, this situation has "
                            f"{len(state.contacts)}")
    c = problem.command
    if objective == "max-margin":
        return max_margin_command(state, problem.p2, speed=c.speed, push=c.push, beta=c.beta,
                                  uncertainty=None if nominal else problem.uncertainty, size=problem.size,
                                  solver=solver, tol=problem.tol, predict_outcome=predict).at(state.rho, state.pose)
    return synthesize_from_state(state, problem.p2, speed=c.speed, push=c.push, beta=c.beta,
                                 uncertainty=None if nominal else problem.uncertainty, solver=solver,
                                 maximize_margin=maximize_margin, force_weight=force_weight,
                                 force_margin=force_margin, slide_margin=slide_margin, tol=problem.tol,
                                 predict=predict, require_unique=require_unique).at(state.rho, state.pose)
