r"""The margin-first command: the command with the largest certified uncertainty scale within the push budget.

``synthesize(..., objective="max-margin")``. Where the tracking QP (:mod:`synth.commands.qp.tracking`) asks for the
desired motion and accepts the margins it gets, this asks for the largest certified scale ``s*``
(:func:`synth.certify.margins.certified_scale`: the outcome is unique and in the desired modes for every
plant in ``s*`` times the uncertainty set) among commands that push no harder than the problem's push:

.. math::

    \max_{v_c}\; s^*(v_c) \quad\textrm{s.t.}\quad |v_c - v_t| \le \textrm{push}.

``s*`` is a sampled black box, so the maximization is a search over candidates, each judged by the
forward model:

1. the closed form (Props. 6 and 8) and the tracking QP, nominal and robust;
2. the robust QP over the uncertainty set scaled by 0.5, 1, 2 and 4;
3. the family that tracks the desired motion exactly at the nominal plant,
   ``v_c = v_t - B^-1 G lam`` with ``lam`` in the desired modes' force cones and ``|B^-1 G lam|`` equal to
   1, 0.7 and 0.4 times the push, over a grid of force directions (the split between two contacts, the
   tangential share of a sticking contact).

Candidates over the budget are scaled back onto it. Each is ranked by a coarse ``s*``; the best four
(and the closed form, so that the result is never below it) get the full ``s*``, and the largest wins,
ties going to the better tracking at the nominal plant. The command's ``details`` give the certified
scale, the winning candidate, and - when ``s* < 1`` - the plant that limits it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from synth._types import Array
from synth.certify.margins import UncertaintyBox, certified_scale, desired_solution, uncertainty_box
from synth.commands.closed_form import closed_form_from_state
from synth.commands.qp.tracking import synthesize_from_state
from synth.commands.result import Command
from synth.errors import IllPosedError, InfeasibleError, SolverError, SynthError
from synth.forward import predict
from synth.geometry.desired import SLIDING_SENSE, desired_modes, desired_velocity_floats
from synth.geometry.state import ContactState
from synth.model.problem import Uncertainty


def _directions(modes: tuple[str, ...], mu: list[float]) -> list[list[float]]:
    """Force directions ``lam`` (one entry per force column of the desired modes: ``lam_n`` per contact, then
    ``lam_t`` for a sticking one) spanning the modes' force cones on a grid."""
    per: list[list[tuple[float, ...]]] = []
    for k, mo in enumerate(modes):
        if SLIDING_SENSE[mo] != 0:
            per.append([(1.0,)])
        else:
            per.append([(1.0, t * mu[k]) for t in np.linspace(-0.8, 0.8, 5)])
    splits = [(1.0,)] if len(modes) == 1 else [(math.cos(a), math.sin(a)) for a in np.linspace(0.05, 1.52, 7)]
    out = []
    for sp in splits:
        for combo in itertools.product(*per):
            lam: list[float] = []
            for w, part in zip(sp, combo, strict=True):
                lam += [w * x for x in part]
            out.append(lam)
    return out


def _columns(state: ContactState, modes: tuple[str, ...]) -> Array:
    """The force columns of the desired modes, shape ``(3, m)``: ``n' - sigma mu v_f`` per sliding contact,
    ``n'`` and ``v_f`` per sticking one."""
    cols = []
    for g, mo in zip(state.contacts, modes, strict=True):
        s = g.scalars
        sig = SLIDING_SENSE[mo]
        if sig == 0:
            cols += [np.array(s.n_prime), np.array(s.v_f)]
        else:
            cols.append(np.array(s.n_prime) - sig * s.mu * np.array(s.v_f))
    return np.array(cols).T


def max_margin_command(state: ContactState, p2: Array, *, speed: float, push: float,
                       beta: tuple[float, ...] = (1.0, 1.0), uncertainty: Uncertainty | None = None,
                       size: float = 1.0, solver: str | None = None, tol: float = 1e-12,
                       predict_outcome: bool = True) -> Command:
    """The command with the largest certified scale within ``|v_c - v_t| <= push`` (see the module docstring).

    Parameters
    ----------
    state : ContactState
        One or two contacts at the nominal plant.
    p2 : array (3,)
        Goal ``(x, y, q)`` [length].
    speed, push : float
        ``|v_t|`` and the push budget [length/s].
    beta : (float, float)
        Prop. 8 weights (for the closed-form candidate).
    uncertainty : Uncertainty, optional
        The set of the certified scale; default :data:`synth.certify.margins.DEFAULT_UNCERTAINTY`.
    size : float
        The object's size [length] (the default set's position scale).
    solver : str, optional
        QP backend of the QP candidates.
    tol : float
        Goal distance below which the command is ill-posed [length].
    predict_outcome : bool
        Attach the forward prediction at the nominal plant.

    Raises
    ------
    IllPosedError
        When no candidate can be formed (at the goal, degenerate C-edge).
    """
    pose = state.pose
    p1 = (pose.x, pose.y, state.rho * pose.phi)
    p2t = (float(p2[0]), float(p2[1]), float(p2[2]))
    v_tt = desired_velocity_floats(state.contacts, p1, p2t, speed, tol=tol)
    v_t = np.array(v_tt)
    modes = desired_modes(state.contacts, v_tt)
    K = len(modes)
    mu0 = float(state.contacts[0].mu)
    box, default = uncertainty_box(uncertainty, mu0, K, size)
    u_set = uncertainty if uncertainty is not None else _as_uncertainty(box)
    cands: list[tuple[str, Array]] = []

    def add(name: str, make: Callable[[], Any]) -> None:
        try:
            v = np.asarray(make(), dtype=float)
        except InfeasibleError as exc:
            if exc.command is None:
                return
            v = np.asarray(exc.command.v_c, dtype=float)
        except (IllPosedError, SolverError, SynthError):
            return
        d = float(np.linalg.norm(v - v_t))
        if d > push * (1.0 + 1e-9):
            v = v_t + (v - v_t) * (push / d)
            name += " (scaled to the push budget)"
        cands.append((name, v))

    K2beta = (float(beta[0]), float(beta[1])) if K == 2 else (1.0, 1.0)
    add("closed form", lambda: closed_form_from_state(state, p2, speed, push, K2beta, tol=tol, predict=False).v_c)
    closed_form = cands[0][1] if cands else None

    def qp(u: Uncertainty | None) -> Array:
        return synthesize_from_state(state, p2, speed=speed, push=push, beta=beta, uncertainty=u, solver=solver,
                                     tol=tol, predict=False, require_unique=False).v_c

    add("tracking QP", lambda: qp(None))
    for s in (0.5, 1.0, 2.0, 4.0):
        add(f"robust QP at {s:g} x the set", lambda s=s: qp(u_set.scaled(s, mu0)))  # type: ignore[misc]
    G = _columns(state, modes)
    WG = state.W @ G
    mus = [float(g.mu) for g in state.contacts]
    for lam in _directions(modes, mus):
        w = WG @ np.array(lam)
        nw = float(np.linalg.norm(w))
        if nw == 0.0:
            continue
        for f in (1.0, 0.7, 0.4):
            cands.append((f"tracking family lam = {np.round(np.array(lam) / nw, 4).tolist()}, {f:g} x push",
                          v_t - w * (f * push / nw)))
    if not cands:
        raise IllPosedError("no candidate command could be formed for the margin-first objective")
    coarse = [certified_scale(state, v, modes, box, coarse=True)[0] for _, v in cands]
    track = [_tracking_error(state, v, modes, v_t) for _, v in cands]
    order = sorted(range(len(cands)), key=lambda i: (-coarse[i], track[i]))
    finalists = order[:4]
    if closed_form is not None and 0 not in finalists:
        finalists.append(0)
    quantum = 1e-9 * max(speed, push)  # tracking errors closer than this are equal: the earlier candidate wins

    def rank(i: int, s: float) -> tuple[float, float]:
        return (s, -round(min(track[i], 1e300 * quantum) / quantum))

    scored = [(i, *certified_scale(state, cands[i][1], modes, box)) for i in sorted(finalists)]
    i_best, s_best, limiting = max(scored, key=lambda t: rank(t[0], t[1]))
    name, v_c = cands[i_best]
    details: dict[str, Any] = {"objective": "max-margin", "certified_scale": s_best, "candidate": name,
                               "candidates": len(cands), "certified_set": box.to_dict(default),
                               "limiting": limiting}
    if s_best < 1.0:
        details["why"] = _why(s_best, limiting, default)
    pred = predict(state, v_c) if predict_outcome else None
    return Command("max-margin", v_c, v_t, v_c - v_t, modes, pred, None, details)


def _as_uncertainty(box: UncertaintyBox) -> Uncertainty:
    return Uncertainty(box.mu, box.normal_angle, box.position)


def _tracking_error(state: ContactState, v_c: Array, modes: tuple[str, ...], v_t: Array) -> float:
    """``|v_o - v_t|`` of the desired solution at the nominal plant (``inf`` without one)."""
    sol = desired_solution(predict(state, v_c), modes)
    return math.inf if sol is None else float(np.linalg.norm(np.asarray(sol.v_o) - v_t))


def _why(s: float, limiting: dict[str, Any] | None, default: bool) -> str:
    what = "the default uncertainty set" if default else "the problem's uncertainty set"
    if s == 0.0:
        head = "no command within the push budget has a unique outcome in the desired modes even at the nominal plant"
    else:
        head = f"no command within the push budget certifies all of {what}: the best certifies {s:.3g} of it"
    if limiting:
        head += (f"; it is limited at mu={limiting['mu']}, normal angles {limiting['normal_angle']}, positions "
                 f"{limiting['position']}, where the outcome is {limiting['outcome']} {limiting['modes']}")
    return head
