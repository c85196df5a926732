"""Graceful degradation of the robust command: the largest fraction of the uncertainty set that can be met.

In closed loop the plant may leave the set the robust QP was asked to cover, or the set may be too large at some
configuration. Refusing there would stop a run that the plain QP would finish. :func:`degraded_command` instead
returns the robust QP (:func:`synth.commands.qp.tracking.synthesize_from_state`) over

1. the whole set, when it can be met;
2. else the largest fraction ``s`` of it, ``uncertainty.scaled(s)``, for which the robust QP succeeds - its
   constraints hold at every vertex scenario and, with two contacts, its outcome is unique there - found by
   bisection to :data:`SCALE_RESOLUTION`; in closed loop, with the previous step's fraction as a hint, that fraction
   or :data:`HINT_STEP` more when it still holds (bisection below it when it does not);
3. else the nominal QP (``s = 0``);

and only raises when not even the nominal QP exists (the contact cannot be maintained). A solver failure at some
fraction (an active set that cycles on a degenerate scenario set) counts as "cannot be met" there and is kept in
``details["solver_failures"]``. ``details["set_scale"]``
is ``s``: the fraction of the set whose vertices the command was synthesized and checked for. It is the QP's
vertex certification, not the sampled certified scale of :func:`synth.certify.margins.margins_from_state`.
"""

from __future__ import annotations

from synth._types import Array
from synth.commands.qp.tracking import synthesize_from_state
from synth.commands.result import Command
from synth.errors import InfeasibleError, SolverError
from synth.geometry.state import ContactState
from synth.model.problem import Uncertainty

#: The bisection on the set's fraction stops when the bracket is narrower than this.
SCALE_RESOLUTION = 1.0 / 32
#: With a hint that holds, one larger fraction is tried (the set is regained step by step, not in one bisection).
HINT_STEP = 1.0 / 8


def _degraded(cmd: Command, s: float, failures: list[str]) -> Command:
    cmd.details["degraded"] = f"the robust QP covers {s:.3g} of the uncertainty set here (the whole set cannot be met)"
    if failures:
        cmd.details["solver_failures"] = list(failures)
    return cmd


def degraded_command(state: ContactState, p2: Array, *, speed: float, push: float, beta: tuple[float, ...],
                     uncertainty: Uncertainty, solver: str | None = None, tol: float = 1e-12, predict: bool = True,
                     hint: float | None = None) -> Command:
    """The robust QP over the largest fraction of ``uncertainty`` that can be met (see the module docstring).

    Parameters
    ----------
    state : ContactState
        The model's contact state at the measured pose.
    p2 : array (3,)
        Goal ``(x, y, q)`` [length].
    speed, push : float
        ``|v_t|`` and the push [length/s].
    beta : tuple of float
        Prop. 8 weights.
    uncertainty : Uncertainty
        The set to cover.
    solver : str, optional
        QP backend.
    tol : float
        Goal distance below which the command is ill-posed [length].
    predict : bool
        Attach the forward prediction at ``state``.
    hint : float, optional
        A fraction to try first when the whole set cannot be met (the previous step's).

    Raises
    ------
    IllPosedError, SolverError
        When not even the nominal QP has a command.
    """
    mu0 = float(state.contacts[0].mu)
    failures: list[str] = []

    def attempt(s: float) -> Command | None:
        u = uncertainty if s >= 1.0 else uncertainty.scaled(s, mu0)  # 0 < s <= 1: the nominal QP is tried below
        try:
            cmd = synthesize_from_state(state, p2, speed=speed, push=push, beta=beta, uncertainty=u, solver=solver,
                                        tol=tol, predict=predict)
        except InfeasibleError:
            return None
        except SolverError as exc:  # a numerical failure at this fraction: reported, and a smaller one is tried
            failures.append(f"{s:.3g} of the set: {exc}")
            return None
        cmd.details["set_scale"] = s
        return cmd

    full = attempt(1.0)
    if full is not None:
        return full
    good, good_cmd, bad = 0.0, None, 1.0
    if hint is not None and SCALE_RESOLUTION <= hint < 1.0:
        # in closed loop the fraction changes slowly: the previous step's, or a little more, usually holds
        c = attempt(hint)
        if c is not None:
            up = min(1.0 - SCALE_RESOLUTION, hint + HINT_STEP)
            c_up = attempt(up) if up > hint else None
            return _degraded(c_up, up, failures) if c_up is not None else _degraded(c, hint, failures)
        bad = hint
    while bad - good > SCALE_RESOLUTION:
        mid = 0.5 * (good + bad)
        c = attempt(mid)
        if c is not None:
            good, good_cmd = mid, c
        else:
            bad = mid
    if good_cmd is not None:
        return _degraded(good_cmd, good, failures)
    nominal = synthesize_from_state(state, p2, speed=speed, push=push, beta=beta, uncertainty=None, solver=solver,
                                    tol=tol, predict=predict)
    nominal.details["set_scale"] = 0.0
    nominal.details["degraded"] = "no fraction of the uncertainty set can be met here: the nominal QP"
    if failures:
        nominal.details["solver_failures"] = list(failures)
    return nominal
