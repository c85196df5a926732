"""Robustness margins of a command: how much can go wrong before the intended modes are lost.

``margins(problem, v_c)`` judges ``v_c`` with the forward model at the nominal contact state and
under perturbations of the friction coefficient, the contact normals and the contact points
(see :mod:`synth.scenarios`). Conditions linear in the perturbation are solved exactly (the
friction interval of one contact); the others by bisection with the forward model.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .checks import check_vector
from .command import desired_modes, desired_velocity, sliding_sense
from .forward import predict
from .problem import Problem
from .scenarios import Scenario, perturb_state
from .state import ContactState, contact_state

Array = NDArray[np.float64]

#: Largest friction coefficient searched [-].
MU_MAX = 10.0


@dataclass(frozen=True)
class Margins:
    """Margins of a command against its intended modes.

    Attributes
    ----------
    holds : bool
        The forward model has a solution in the intended modes at the nominal state.
    unique : bool
        That solution is the only one.
    min_normal_force : float
        Smallest normal force of that solution [force]; ``nan`` when it does not hold.
    sliding_speed_margin : float
        Smallest sliding speed in the intended sense over the sliding contacts [length/s]
        (``inf`` when no contact slides).
    stick_friction_margin : float
        Smallest ``mu lam_n - |lam_t|`` over the sticking contacts [force] (``inf`` when none sticks).
    mu_interval : (float, float)
        The friction coefficients (all contacts together) for which the intended modes hold;
        the upper end is capped at ``MU_MAX``.
    mu_exact : bool
        Whether ``mu_interval`` was solved exactly (linear condition) rather than by bisection.
    normal_angle : float
        Largest error on every normal (independently, ``+-``) tolerated [rad].
    position : float
        Largest contact-point displacement along the edge tolerated [length].
    modes : tuple of str
        The intended modes.
    """

    holds: bool
    unique: bool
    min_normal_force: float
    sliding_speed_margin: float
    stick_friction_margin: float
    mu_interval: tuple[float, float]
    mu_exact: bool
    normal_angle: float
    position: float
    modes: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        d = dict(self.__dict__)
        d["mu_interval"] = list(self.mu_interval)
        d["modes"] = list(self.modes)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) and k != "sliding_speed_margin"
                    else v) for k, v in d.items()}


def _desired_solution(state: ContactState, v_c: Array, modes: tuple[str, ...]) -> Any:
    pred = predict(state, v_c)
    for s in pred.solutions:
        if tuple(s.modes) == tuple(modes):
            return s, pred
    return None, pred


def _holds(state: ContactState, v_c: Array, modes: tuple[str, ...]) -> bool:
    return _desired_solution(state, v_c, modes)[0] is not None


def _with_mu(state: ContactState, mu: float) -> ContactState:
    return replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts))


def mu_interval_exact_one(state: ContactState, v_c: Array, mode: str) -> tuple[float, float]:
    """Exact friction interval of one contact, for which its intended mode holds.

    Sliding with sense ``sigma``: ``lam = N / (alpha - sigma mu beta)`` with ``N = -n'.v_c``,
    ``alpha = n'^T W n'``, ``beta = n'^T W v_f`` (``W = B^-1``); ``lam >= 0`` and
    ``sigma v_f . v_o >= 0`` are both linear in ``mu`` once multiplied by the positive denominator.
    Sticking: the forces do not depend on ``mu``; the mode holds for ``mu >= |lam_t| / lam_n``.
    """
    g = state.contacts[0]
    W = np.linalg.inv(state.damping)
    a, f = g.n_prime, g.v_f
    sig = sliding_sense(mode)
    N = -float(a @ v_c)
    if sig == 0:
        M = np.array([[a @ W @ a, a @ W @ f], [f @ W @ a, f @ W @ f]])
        lam = np.linalg.solve(M, -np.array([a @ v_c, f @ v_c]))
        if lam[0] < 0:
            return (math.nan, math.nan)
        lo = abs(lam[1]) / lam[0] if lam[0] > 0 else (0.0 if abs(lam[1]) == 0 else math.inf)
        return (lo, MU_MAX) if lo <= MU_MAX else (math.nan, math.nan)
    alpha, beta, delta = float(a @ W @ a), float(a @ W @ f), float(f @ W @ f)
    fv = float(f @ v_c)
    lo, hi = 0.0, MU_MAX
    # Half-lines c0 + c1 mu >= 0 (strict for the denominator).
    conds = [(alpha, -sig * beta), (sig * (fv * alpha + N * beta), -(fv * beta + N * delta))]
    if N < 0:
        return (math.nan, math.nan)
    for c0, c1 in conds:
        if abs(c1) < 1e-300:
            if c0 < 0:
                return (math.nan, math.nan)
            continue
        root = -c0 / c1
        if c1 > 0:
            lo = max(lo, root)
        else:
            hi = min(hi, root)
    return (lo, hi) if lo <= hi else (math.nan, math.nan)


def _interval_bisect(pred: Callable[[float], bool], x0: float, lo_lim: float, hi_lim: float,
                     tol: float = 1e-9) -> tuple[float, float]:
    """The interval around ``x0`` on which ``pred`` holds (scan then bisect on each side)."""

    def edge(direction: float, limit: float) -> float:
        good = x0
        step = max(1e-3, abs(x0) * 0.05)
        while True:
            x = good + direction * step
            if (direction > 0 and x >= limit) or (direction < 0 and x <= limit):
                return limit if pred(limit) else _bisect(good, limit)
            if not pred(x):
                return _bisect(good, x)
            good = x
            step *= 1.6

    def _bisect(good: float, bad: float) -> float:
        while abs(bad - good) > tol * max(1.0, abs(good)):
            mid = 0.5 * (good + bad)
            if pred(mid):
                good = mid
            else:
                bad = mid
        return good

    return edge(-1.0, lo_lim), edge(+1.0, hi_lim)


def _box_radius(pred_vec: Callable[[Array], bool], dims: int, r_max: float, tol: float) -> float:
    """Largest ``r`` with ``pred`` true on the whole box ``[-r, r]^dims`` (sampled on rays to the
    box boundary and its corners, bisection along each)."""
    dirs: list[Array] = []
    grid = np.linspace(-1, 1, 9)
    for face in range(dims):
        for sgn in (-1.0, 1.0):
            for rest in itertools.product(grid, repeat=dims - 1):
                v = np.array(list(rest[:face]) + [sgn] + list(rest[face:]))
                dirs.append(v)
    best = r_max
    for d in dirs:
        if pred_vec(best * d):
            continue
        good, bad = 0.0, best
        # step out from 0 to find the first failure along the ray
        r = min(best, tol * 16)
        while r < best and pred_vec(r * d):
            good, r = r, r * 2
        bad = min(r, best)
        while bad - good > tol:
            mid = 0.5 * (good + bad)
            if pred_vec(mid * d):
                good = mid
            else:
                bad = mid
        best = min(best, good)
    return best


def margins_from_state(state: ContactState, v_c: Array, modes: tuple[str, ...], *, size: float = 1.0) -> Margins:
    """Margins of ``v_c`` at a prepared contact state for the intended ``modes``."""
    v_c = np.asarray(v_c, dtype=float)
    K = len(state.contacts)
    sol, pred = _desired_solution(state, v_c, modes)
    if sol is None:
        return Margins(False, False, math.nan, math.nan, math.nan, (math.nan, math.nan), False, 0.0, 0.0, modes)
    lam_n = np.asarray(sol.lam_n)
    lam_t = np.asarray(sol.lam_t)
    slide = [sliding_sense(m) * float(g.v_f @ sol.v_o) for g, m in zip(state.contacts, modes, strict=True)
             if sliding_sense(m) != 0]
    stick = [g.mu * lam_n[k] - abs(lam_t[k]) for k, (g, m) in enumerate(zip(state.contacts, modes, strict=True))
             if sliding_sense(m) == 0]
    if K == 1:
        mu_iv, exact = mu_interval_exact_one(state, v_c, modes[0]), True
    else:
        mu0 = float(state.contacts[0].mu)
        mu_iv = _interval_bisect(lambda m: _holds(_with_mu(state, m), v_c, modes), mu0, 0.0, MU_MAX)
        exact = False
    zeros = (0.0,) * K

    def angle_ok(th: Array) -> bool:
        return _holds(perturb_state(state, Scenario(None, tuple(float(t) for t in th), zeros)), v_c, modes)

    def pos_ok(de: Array) -> bool:
        return _holds(perturb_state(state, Scenario(None, zeros, tuple(float(t) for t in de))), v_c, modes)

    ang = _box_radius(angle_ok, K, math.pi / 4, 1e-7)
    pos = _box_radius(pos_ok, K, size, 1e-7 * size)
    return Margins(True, pred.status == "unique", float(np.min(lam_n)), float(min(slide)) if slide else math.inf,
                   float(min(stick)) if stick else math.inf, (float(mu_iv[0]), float(mu_iv[1])), exact, ang, pos, modes)


def margins(problem: Problem, v_c: Array) -> Margins:
    """Margins of command ``v_c`` for ``problem`` at its start.

    The intended modes are those of the desired motion (Props. 5 and 7) toward the goal.
    """
    state = contact_state(problem)
    v_c = check_vector(v_c, "v_c")
    v_t = desired_velocity(state.contacts, problem.p1, problem.p2, problem.command.speed, tol=problem.tol)
    return margins_from_state(state, np.asarray(v_c, dtype=float), desired_modes(state.contacts, v_t),
                              size=problem.size)
