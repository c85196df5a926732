r"""Robustness margins of a command: how much can go wrong before its outcome is no longer guaranteed.

Every margin here is a **guarantee**: inside it the forward model's outcome is *unique and in the desired
modes* (:func:`guaranteed`), not merely possible. ``margins(problem, v_c)`` judges ``v_c`` at the
nominal contact state and under perturbations of the friction coefficient, the contact normals and
the contact points (:mod:`synth.certify.scenarios`):

``mu_interval``
    The friction coefficients (one value for every contact) around the nominal one for which the
    outcome is guaranteed. **Exact** for one and two contacts: the outcome can only change at the
    breakpoints of :func:`synth.certify.breakpoints.mu_breakpoints` (roots of the mode conditions, polynomials
    in ``mu``); the forward model is evaluated on every piece between them and at every breakpoint,
    and an open end is located by bisection to ``1e-12`` relative, keeping the guaranteed side.
    ``mu_interval_exists`` is the wider interval where the desired solution merely *exists*.
``normal_angle``, ``position``
    The largest ``r`` such that every combination of per-contact normal rotations in ``[-r, r]``
    [rad] (contact-point shifts along the contact tangent in ``[-r, r]`` [length]) is guaranteed.
    **Sampled** (:func:`box_radius`): the first failure along rays from the nominal point through
    every point of a 9-per-dimension grid on the box boundary, scanned in 32 steps and bisected to
    ``1e-7`` (relative to the search range), then the whole box checked on a ``21^K`` grid and shrunk
    past any failure found.
``certified_scale``
    The largest ``s`` such that every plant in ``s`` times the uncertainty set (the problem's
    ``[uncertainty]``, or :data:`DEFAULT_UNCERTAINTY` relative to the problem when it has none; friction,
    normals and positions jointly) is guaranteed. **Sampled** (:func:`certified_scale`): rays through the
    vertices, the face and edge centres and 64 Halton points of the set's boundary, scanned in 16 steps
    and bisected to ``1e-3``, then 256 random points of the final set checked; capped at
    :data:`SCALE_MAX`.

The method of each margin is in :attr:`Margins.methods` (``computed`` in ``synth margins --json``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from synth._types import Array
from synth.certify.breakpoints import breakpoints_complete, mu_breakpoints
from synth.certify.scenarios import Scenario, perturb_state
from synth.checks import check_vector
from synth.forward import predict
from synth.forward.results import Prediction, Solution
from synth.geometry.desired import desired_modes, desired_velocity, sliding_sense
from synth.geometry.state import ContactState, contact_state
from synth.model.problem import Problem, Uncertainty

#: Largest friction coefficient searched [-].
MU_MAX = 10.0
#: Largest certified scale searched: a set ten times the given one is "at least 10".
SCALE_MAX = 10.0
#: The uncertainty set of :func:`certified_scale` for a problem without ``[uncertainty]``: friction
#: ``mu (1 -+ 0.2)`` (at least ``+-0.02``), normals ``+-0.02`` rad (1.1 degree), contact points ``+-0.01``
#: times the object's size.
DEFAULT_UNCERTAINTY = {"mu_rel": 0.2, "mu_abs": 0.02, "normal_angle": 0.02, "position_rel": 0.01}

METHODS = {
    "mu_interval": "exact: the forward model on every piece between the breakpoints of the mode conditions in mu "
                   "(roots of polynomials) and at each breakpoint; open ends bisected to 1e-12",
    "mu_interval_sampled": "sampled: a scan of 2001 points of [0, MU_MAX] and bisection to 1e-12 (more than two "
                           "contacts, or a mode system singular for every mu: no exact breakpoints)",
    "normal_angle": "sampled: first failure on rays through a 9-per-dimension grid of the box boundary (32 steps, "
                    "bisection to 1e-7), then the box checked on a 21^K grid",
    "position": "sampled: as normal_angle, the search range being the object's size",
    "certified_scale": "sampled: first failure on rays through the vertices, face and edge centres and 64 Halton "
                       "points of the set's boundary (16 steps, bisection to 1e-3), then 256 random points checked",
}


def guaranteed(pred: Prediction, modes: Sequence[str]) -> bool:
    """Whether a prediction is a guarantee for ``modes``: one solution, with a unique velocity, in those modes."""
    return pred.status == "unique" and tuple(pred.solutions[0].modes) == tuple(modes)


def desired_solution(pred: Prediction, modes: Sequence[str]) -> Solution | None:
    """The solution in ``modes``, if the prediction has one."""
    for s in pred.solutions:
        if tuple(s.modes) == tuple(modes):
            return s
    return None


@dataclass(frozen=True)
class Margins:
    """Margins of a command against its desired modes; every margin is a guarantee (module docstring).

    Attributes
    ----------
    holds : bool
        The outcome at the nominal state is unique and in the desired modes (:func:`guaranteed`).
    exists : bool
        A solution in the desired modes exists at the nominal state (possibly beside others).
    unique : bool
        The nominal outcome is unique (whatever its modes).
    min_normal_force : float
        Smallest normal force of the desired solution [force]; ``nan`` when it does not exist.
    sliding_speed_margin : float
        Smallest sliding speed in the intended sense over the sliding contacts [length/s]
        (``inf`` when no contact slides; ``nan`` without a desired solution).
    stick_friction_margin : float
        Smallest ``mu lam_n - |lam_t|`` over the sticking contacts [force] (``inf`` when none sticks).
    mu_interval : (float, float)
        Friction coefficients (all contacts together) around the nominal one with a guaranteed outcome;
        capped at ``[0, MU_MAX]``; ``(nan, nan)`` when the outcome is not guaranteed at the nominal state.
    mu_interval_exists : (float, float)
        Where the desired solution exists (it may be accompanied by others).
    normal_angle : float
        Largest error on every contact normal (independently, ``+-``) with a guaranteed outcome [rad].
    position : float
        Largest contact-point displacement along the contact tangent (each contact independently, ``+-``)
        with a guaranteed outcome [length].
    certified_scale : float
        Largest ``s`` such that the outcome is guaranteed for every plant in ``s`` times
        :attr:`certified_set` (0 when it is not guaranteed at the nominal state; at most ``SCALE_MAX``).
    certified_set : dict
        The set ``certified_scale`` refers to: ``mu`` interval, ``normal_angle`` [rad], ``position``
        [length], and ``default`` (True when the problem has no ``[uncertainty]``).
    limiting : dict or None
        A plant just outside ``certified_scale`` times the set and its outcome (what limits the scale).
    modes : tuple of str
        The desired modes.
    methods : dict
        How each margin was computed (exact or sampled, with the sampling).
    """

    holds: bool
    exists: bool
    unique: bool
    min_normal_force: float
    sliding_speed_margin: float
    stick_friction_margin: float
    mu_interval: tuple[float, float]
    mu_interval_exists: tuple[float, float]
    normal_angle: float
    position: float
    certified_scale: float
    certified_set: dict[str, Any]
    limiting: dict[str, Any] | None
    modes: tuple[str, ...]
    methods: dict[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``docs/output-format.md``): non-finite numbers become ``None`` (``inf``, "no sliding /
        sticking contact", as well as ``nan``, "no desired solution"); ``normal_angle`` is ``normal_angle_rad``, here
        and in ``certified_set``, ``limiting`` and ``computed`` (:attr:`methods`: how each margin was computed;
        ``methods`` names the commands in the outputs)."""

        def clean(v: Any) -> Any:
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, (list, tuple)):
                return [clean(x) for x in v]
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return v

        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["modes"] = list(self.modes)
        # output keys carry their fixed unit (docs/output-format.md): the angles are in radians
        d = _rad(d)
        for key in ("certified_set", "limiting", "methods"):
            if isinstance(d.get(key), dict):
                d[key] = _rad(d[key])
        d["computed"] = d.pop("methods")  # how each margin was computed ("methods" are the commands' in outputs)
        return {k: clean(v) for k, v in d.items()}


def _rad(d: dict[str, Any]) -> dict[str, Any]:
    """``d`` with its key ``normal_angle`` [rad] renamed ``normal_angle_rad``, in place of order."""
    return {("normal_angle_rad" if k == "normal_angle" else k): v for k, v in d.items()}


def _with_mu(state: ContactState, mu: float) -> ContactState:
    return replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts))


# --------------------------------------------------------------------------------------------
# One parameter: intervals from breakpoints
# --------------------------------------------------------------------------------------------


def interval_around(pred: Callable[[float], bool], x0: float, lo: float, hi: float,
                    breakpoints: Sequence[float], *, rel_tol: float = 1e-12) -> tuple[float, float] | None:
    """The largest interval around ``x0`` inside ``[lo, hi]`` on which ``pred`` holds, when ``pred`` can only
    change value at ``breakpoints``.

    ``pred`` is evaluated at ``x0``, at every breakpoint and at the middle of every piece between them;
    an end where ``pred`` fails *at* the breakpoint is located by bisection inside the adjacent piece, to
    ``rel_tol`` relative, returning the side where it holds. Returns ``None`` when ``pred(x0)`` fails.
    """
    if not pred(x0):
        return None
    pts = sorted({lo, hi, *(b for b in breakpoints if lo < b < hi)})
    tol = rel_tol * max(1.0, abs(hi), abs(lo))

    def bisect(good: float, bad: float) -> float:
        while abs(bad - good) > tol:
            mid = 0.5 * (good + bad)
            if pred(mid):
                good = mid
            else:
                bad = mid
        return good

    def extend(direction: int) -> float:
        # the breakpoints beyond x0 in this direction, nearest first
        ahead = [p for p in pts if p > x0] if direction > 0 else [p for p in reversed(pts) if p < x0]
        here = x0
        for p in ahead:
            mid = 0.5 * (here + p)
            if mid != here and not pred(mid):
                return bisect(here, mid)
            if not pred(p):
                return bisect(mid if mid != here else here, p)
            here = p
        return here

    return extend(-1), extend(+1)


def _scan_breakpoints(lo: float, hi: float, n: int = 2001) -> list[float]:
    return list(np.linspace(lo, hi, n)[1:-1])


def _mu_breaks(state: ContactState, v_c: Array) -> tuple[list[float], bool]:
    """The points where the outcome for ``v_c`` can change along a common ``mu`` in ``[0, MU_MAX]``, and whether they
    are exact (one or two contacts whose mode systems are regular but at isolated ``mu``, see
    :func:`synth.certify.breakpoints.breakpoints_complete`) or a scan."""
    exact = len(state.contacts) <= 2 and breakpoints_complete(state, MU_MAX)
    return (mu_breakpoints(state, v_c, MU_MAX) if exact else _scan_breakpoints(0.0, MU_MAX)), exact


def mu_interval(state: ContactState, v_c: Array, pred: Callable[[ContactState], bool],
                mu0: float, *, breaks: tuple[list[float], bool] | None = None) -> tuple[tuple[float, float], bool]:
    """Interval of common friction coefficients around ``mu0`` where ``pred(state at mu)`` holds, and whether it is
    exact (breakpoints known: one or two contacts whose mode systems are regular but at isolated ``mu``, see
    :func:`synth.certify.breakpoints.breakpoints_complete`) or sampled. ``breaks``: :func:`_mu_breaks` of the same
    state and command, when the caller has them already."""
    bps, exact = _mu_breaks(state, v_c) if breaks is None else breaks
    iv = interval_around(lambda m: pred(_with_mu(state, m)), min(max(mu0, 0.0), MU_MAX), 0.0, MU_MAX, bps)
    return ((math.nan, math.nan) if iv is None else iv), exact


# --------------------------------------------------------------------------------------------
# Boxes: sampled rays
# --------------------------------------------------------------------------------------------


def _first_failure(ok: Callable[[Array], bool], u: Array, t_max: float, steps: int, tol: float) -> float:
    """The first ``t`` in ``(0, t_max]`` with ``ok(t u)`` false, scanning ``steps`` equal steps and bisecting to
    ``tol``; ``t_max`` when none is found."""
    good = 0.0
    for j in range(1, steps + 1):
        t = t_max * j / steps
        if not ok(t * u):
            bad = t
            while bad - good > tol:
                mid = 0.5 * (good + bad)
                if ok(mid * u):
                    good = mid
                else:
                    bad = mid
            return good
        good = t
    return t_max


def box_radius(ok: Callable[[Array], bool], dims: int, r_max: float, tol: float, *, grid: int = 9,
               steps: int = 32, check: int = 21) -> float:
    """Largest ``r <= r_max`` with ``ok`` true on the box ``[-r, r]^dims`` (sampled, see the module docstring).

    Rays from the origin through every point of a ``grid``-per-dimension grid on the unit box's boundary
    are scanned for their first failure; the smallest gives ``r``, which is then checked on a
    ``check^dims`` grid of the box and reduced below any failing point's infinity norm.
    """
    if dims == 0:
        return r_max
    g = np.linspace(-1.0, 1.0, grid)
    dirs = [np.array(p) for p in itertools.product(g, repeat=dims) if max(abs(x) for x in p) == 1.0]
    r = r_max
    for u in dirs:
        r = min(r, _first_failure(ok, u, r, steps, tol))
        if r <= 0.0:
            return 0.0
    c = np.linspace(-1.0, 1.0, check)
    for _ in range(8):
        worst = None
        for p in itertools.product(c, repeat=dims):
            x = r * np.array(p)
            if not ok(x):
                n = float(np.max(np.abs(x)))
                worst = n if worst is None else min(worst, n)
        if worst is None:
            return r
        r = 0.999 * worst
    return r


def _halton(n: int, dims: int) -> Array:
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29][:dims]
    out = np.empty((n, dims))
    for j, b in enumerate(primes):
        for i in range(n):
            f, x, k = 1.0, 0.0, i + 1
            while k > 0:
                f /= b
                x += f * (k % b)
                k //= b
            out[i, j] = x
    return out


@dataclass(frozen=True)
class UncertaintyBox:
    """An uncertainty set as a box in ``D`` unit coordinates ``u in [-1, 1]^D`` around the nominal plant:
    friction (one coordinate when its interval is not a point), then per contact normal angle and contact
    position (when non-zero)."""

    mu0: float
    mu: tuple[float, float] | None
    normal_angle: float
    position: float
    K: int

    @property
    def dims(self) -> int:
        """The number of uncertain parameters ``D``."""
        return (self.mu is not None) + self.K * ((self.normal_angle > 0) + (self.position > 0))

    def scenario(self, s: float, u: Array) -> Scenario:
        """The plant at ``s`` times the point ``u`` of the unit box."""
        i = 0
        mu = None
        if self.mu is not None:
            lo, hi = self.mu
            a = float(u[0])
            mu = max(0.0, self.mu0 + s * a * ((self.mu0 - lo) if a < 0 else (hi - self.mu0)))
            i = 1
        th = de = (0.0,) * self.K
        if self.normal_angle > 0:
            th = tuple(min(math.pi / 4, max(-math.pi / 4, s * self.normal_angle * float(x))) for x in u[i:i + self.K])
            i += self.K
        if self.position > 0:
            de = tuple(s * self.position * float(x) for x in u[i:i + self.K])
        return Scenario(mu, th, de)

    def to_dict(self, default: bool) -> dict[str, Any]:
        """JSON-ready form."""
        return {"mu": None if self.mu is None else list(self.mu), "normal_angle": self.normal_angle,
                "position": self.position, "default": default}


def uncertainty_box(u: Uncertainty | None, mu0: float, K: int, size: float) -> tuple[UncertaintyBox, bool]:
    """The box of ``u``, or of :data:`DEFAULT_UNCERTAINTY` when ``u`` is None; and whether it is the default."""
    if u is None:
        dm = max(DEFAULT_UNCERTAINTY["mu_rel"] * mu0, DEFAULT_UNCERTAINTY["mu_abs"])
        return UncertaintyBox(mu0, (max(0.0, mu0 - dm), mu0 + dm), DEFAULT_UNCERTAINTY["normal_angle"],
                              DEFAULT_UNCERTAINTY["position_rel"] * size, K), True
    mu = u.mu if u.mu is not None and u.mu[0] < u.mu[1] else None
    return UncertaintyBox(mu0, mu, u.normal_angle, u.position, K), False


def certified_scale(state: ContactState, v_c: Array, modes: Sequence[str], box: UncertaintyBox, *,
                    coarse: bool = False, seed: int = 0) -> tuple[float, dict[str, Any] | None]:
    """Largest ``s <= SCALE_MAX`` such that the outcome of ``v_c`` is guaranteed for every plant in ``s`` times
    ``box`` (sampled, see the module docstring), and the limiting plant (a failing scenario with its outcome).

    ``coarse=True`` (for comparing many candidate commands): rays through the vertices and face centres
    only, 8 steps, bisection to 1e-2, no final check.
    """
    v_c = np.asarray(v_c, dtype=float)
    D = box.dims
    limiting: list[Any] = [None]

    def ok_at(s: float, u: Array) -> bool:
        sc = box.scenario(s, u)
        pred = predict(perturb_state(state, sc), v_c)
        if guaranteed(pred, modes):
            return True
        if limiting[0] is None or s < limiting[0][0]:
            limiting[0] = (s, sc, pred)
        return False

    if not ok_at(0.0, np.zeros(D)):
        return 0.0, _limit_dict(limiting[0])
    if D == 0:
        return SCALE_MAX, None
    dirs: list[Array] = [np.array(p, dtype=float) for p in itertools.product((-1.0, 1.0), repeat=D)]
    for i in range(D):
        for sg in (-1.0, 1.0):
            e = np.zeros(D)
            e[i] = sg
            dirs.append(e)
    if not coarse:
        for i, j in itertools.combinations(range(D), 2):
            for a, b in itertools.product((-1.0, 1.0), repeat=2):
                e = np.zeros(D)
                e[i], e[j] = a, b
                dirs.append(e)
        h = 2.0 * _halton(64, D) - 1.0
        dirs += [x / float(np.max(np.abs(x))) for x in h if float(np.max(np.abs(x))) > 0]
    steps, tol = (8, 1e-2) if coarse else (16, 1e-3)
    s = SCALE_MAX
    for u in dirs:

        def along(x: Array, u: Array = u) -> bool:
            return ok_at(float(x[0]), u)

        s = min(s, _first_failure(along, np.ones(1), s, steps, tol * max(1.0, s)))
        if s <= 0.0:
            break
    if not coarse and s > 0.0:
        rng = np.random.default_rng(seed)
        for _ in range(8):
            pts = rng.uniform(-1.0, 1.0, (256, D))
            worst = None
            for x in pts:
                n = float(np.max(np.abs(x)))
                if n > 0 and not ok_at(s * n, x / n):
                    worst = s * n if worst is None else min(worst, s * n)
            if worst is None:
                break
            s = 0.999 * worst
    return s, _limit_dict(limiting[0])


def _limit_dict(lim: Any) -> dict[str, Any] | None:
    if lim is None:
        return None
    s, sc, pred = lim
    return {"scale": s, "mu": sc.mu, "normal_angle": list(sc.theta), "position": list(sc.delta),
            "outcome": pred.status, "modes": [list(x.modes) for x in pred.solutions]}


# --------------------------------------------------------------------------------------------
# The margins of a command
# --------------------------------------------------------------------------------------------


def margins_from_state(state: ContactState, v_c: Array, modes: tuple[str, ...], *, size: float = 1.0,
                       uncertainty: Uncertainty | None = None) -> Margins:
    """Margins of ``v_c`` at a prepared contact state for the desired ``modes``.

    Parameters
    ----------
    state : ContactState
        The nominal contact state.
    v_c : array (3,)
        The command [length/s].
    modes : tuple of str
        The desired modes.
    size : float
        The object's size [length]: the search range of the position margin and the scale of the
        default uncertainty set.
    uncertainty : Uncertainty, optional
        The set of :attr:`Margins.certified_scale` (default :data:`DEFAULT_UNCERTAINTY`).
    """
    v_c = np.asarray(v_c, dtype=float)
    K = len(state.contacts)
    pred = predict(state, v_c)
    sol = desired_solution(pred, modes)
    holds = guaranteed(pred, modes)
    mu0 = float(state.contacts[0].mu) if K else 0.0
    box, default = uncertainty_box(uncertainty, mu0, K, size)
    methods = {k: METHODS[k] for k in ("normal_angle", "position", "certified_scale")}
    if sol is None:
        nan2 = (math.nan, math.nan)
        return Margins(False, False, pred.status == "unique", math.nan, math.nan, math.nan, nan2, nan2, 0.0, 0.0,
                       0.0, box.to_dict(default), None, modes, {"mu_interval": METHODS["mu_interval"], **methods})
    lam_n = np.asarray(sol.lam_n)
    lam_t = np.asarray(sol.lam_t)
    slide = [sliding_sense(m) * float(g.v_f @ sol.v_o) for g, m in zip(state.contacts, modes, strict=True)
             if sliding_sense(m) != 0]
    stick = [g.mu * lam_n[k] - abs(lam_t[k]) for k, (g, m) in enumerate(zip(state.contacts, modes, strict=True))
             if sliding_sense(m) == 0]
    breaks = _mu_breaks(state, v_c)  # once for both intervals
    mu_g, exact = mu_interval(state, v_c, lambda st: guaranteed(predict(st, v_c), modes), mu0, breaks=breaks)
    mu_e, _ = mu_interval(state, v_c, lambda st: desired_solution(predict(st, v_c), modes) is not None, mu0,
                          breaks=breaks)
    methods["mu_interval"] = METHODS["mu_interval" if exact else "mu_interval_sampled"]
    if holds:
        zeros = (0.0,) * K

        def angle_ok(th: Array) -> bool:
            sc = Scenario(None, tuple(float(t) for t in th), zeros)
            return guaranteed(predict(perturb_state(state, sc), v_c), modes)

        def pos_ok(de: Array) -> bool:
            sc = Scenario(None, zeros, tuple(float(t) for t in de))
            return guaranteed(predict(perturb_state(state, sc), v_c), modes)

        ang = box_radius(angle_ok, K, math.pi / 4, 1e-7)
        pos = box_radius(pos_ok, K, size, 1e-7 * size)
        s, limiting = certified_scale(state, v_c, modes, box)
    else:
        ang = pos = s = 0.0
        limiting = None
    return Margins(holds, True, pred.status == "unique", float(np.min(lam_n)),
                   float(min(slide)) if slide else math.inf, float(min(stick)) if stick else math.inf,
                   (float(mu_g[0]), float(mu_g[1])), (float(mu_e[0]), float(mu_e[1])), ang, pos, s,
                   box.to_dict(default), limiting, modes, methods)


def margins(problem: Problem, v_c: Array) -> Margins:
    """Margins of command ``v_c`` for ``problem`` at its start (certified scale over its ``[uncertainty]``).

    The desired modes are those of the desired motion (Props. 5 and 7) toward the goal.
    """
    state = contact_state(problem)
    v_c = check_vector(v_c, "v_c")
    v_t = desired_velocity(state.contacts, problem.p1, problem.p2, problem.command.speed, tol=problem.tol)
    return margins_from_state(state, np.asarray(v_c, dtype=float), desired_modes(state.contacts, v_t),
                              size=problem.size, uncertainty=problem.uncertainty)
