"""The QP synthesizer: ``synthesize(problem) -> Command``.

Nominal problems get the QP of :mod:`synth.commands.qp.build` over one scenario; problems with
``[uncertainty]`` get it over every vertex of the uncertainty box with minimum normal-force and
sliding-speed margins. Two contacts under uncertainty (or ``maximize_margin=True``, or by default
when the plain command's outcome is ambiguous) first choose
the force split and the push that maximize the smallest normal force, within a push budget
``|B^-1 g| <= push``, and exclude commands that can also jam (both contacts sticking at
``v_o = 0``) by keeping ``-B v_c`` outside the combined friction cone.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

import synth.forward as _forward
from synth._types import Array
from synth.certify.scenarios import Scenario, perturb_state, vertex_contacts, vertex_scenarios
from synth.commands.qp.backends import solve_qp, stacked
from synth.commands.qp.build import (
    CommandQP,
    build_command_qp,
    check_pair_presses,
    check_presses,
    force_columns,
    force_targets,
    reaction_columns,
)
from synth.commands.qp.fast_nominal import assemble
from synth.commands.qp.kkt_point import kkt_point
from synth.commands.qp.margin2 import ReducedMarginQP, reduced_margin_qp
from synth.commands.qp.nominal import build_nominal_qp_floats, nominal_parts
from synth.commands.qp.split import unique_force_split
from synth.commands.result import Command, SolverInfo
from synth.errors import InfeasibleError, SolverError
from synth.forward import predict as _forward_predict
from synth.forward.fast_batch import contact_floats, unique_sliding
from synth.forward.results import SLIDE_NEG, SLIDE_POS
from synth.geometry import vec3
from synth.geometry.cone import cone_distance
from synth.geometry.desired import SLIDING_SENSE, desired_modes, desired_velocity_floats
from synth.geometry.state import ContactState
from synth.model.problem import Uncertainty


def _fibonacci_sphere(n: int) -> Array:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    a = np.pi * (1 + 5**0.5) * i
    return np.column_stack((r * np.cos(a), r * np.sin(a), z))


_SPHERE = _fibonacci_sphere(400)

#: The forward model's mode codes of the sliding modes (:mod:`synth.forward.results`).
_CODES = {"slide+": SLIDE_POS, "slide-": SLIDE_NEG}

#: ``[False]``: never reduce the two-contact margin QP (:mod:`synth.commands.qp.margin2`); the tests compare both.
_REDUCE = [True]


def _with_rows(qp: CommandQP, G: Array, h: Array) -> CommandQP:
    """``qp`` with the inequality rows ``G x <= h`` appended (``G`` may be narrower than ``x``)."""
    if G.shape[0] == 0:
        return qp
    Gf = np.zeros((G.shape[0], qp.n))
    Gf[:, :G.shape[1]] = G
    return replace(qp, G=np.vstack([qp.G, Gf]), h=np.concatenate([qp.h, h]))


def _add_margin_variable(qp: CommandQP, scale: float) -> CommandQP:
    """Append a variable ``tau`` with ``lam_n >= scale * tau`` for every normal force."""
    n = qp.n
    P = np.zeros((n + 1, n + 1))
    P[:n, :n] = qp.P
    q = np.concatenate([qp.q, [0.0]])
    G = np.hstack([qp.G, np.zeros((qp.G.shape[0], 1))])
    A = np.hstack([qp.A, np.zeros((qp.A.shape[0], 1))])
    idx = [c.index for c in qp.columns if c.kind == "n"]
    rows = np.zeros((len(idx), n + 1))
    rows[np.arange(len(idx)), idx] = -1.0
    rows[:, n] = scale
    V = [np.hstack([v, np.zeros((3, 1))]) for v in qp.velocity_maps]
    return replace(qp, P=P, q=q, G=np.vstack([G, rows]), h=np.concatenate([qp.h, np.zeros(len(idx))]), A=A,
                   velocity_maps=V)


def _push_budget(W: Array, Gnom: Array, push: float) -> tuple[Array, Array]:
    """Rows ``a_i . (W G lam) <= push`` over 400 directions ``a_i``: an outer polyhedral approximation of
    ``|B^-1 g_nominal| <= push`` (within 1 %), for the nominal scenario's forces (columns ``3..3+m``)."""
    m = Gnom.shape[1]
    G = np.zeros((_SPHERE.shape[0], 3 + m))
    G[:, 3:] = _SPHERE @ (W @ Gnom)
    return G, np.full(_SPHERE.shape[0], push)


def _jam_facet(st: ContactState, v_c: Array) -> Array | None:
    """Unit normal ``h`` of the facet of the combined friction cone ``K`` that ``-B v_c`` is closest to
    leaving (``h . k >= 0`` on ``K``); None when ``K`` has no facet."""
    gens = [g.n_prime + s * g.mu * g.v_f for g in st.contacts for s in (1.0, -1.0)]
    Bv = st.damping @ v_c
    best: tuple[float, Array] | None = None
    for i in range(len(gens)):
        for j in range(i + 1, len(gens)):
            h = np.cross(gens[i], gens[j])
            nh = float(np.linalg.norm(h))
            if nh < 1e-12:
                continue
            h = h / nh
            d = np.array([h @ e for e in gens])
            if np.all(d <= 1e-9):
                h = -h
            elif not np.all(d >= -1e-9):
                continue
            score = float(h @ Bv)
            if best is None or score > best[0]:
                best = (score, h)
    return None if best is None else best[1]


def _jam_inevitable(st: ContactState, v_t: Array) -> bool:
    """Whether ``-B v_t`` lies in the combined friction cone ``K``.

    A command that slides at ``v_t`` has ``-B v_c = g - B v_t`` with ``g`` in ``K``; if ``-B v_t`` is in
    ``K`` too, so is ``-B v_c``, and the jammed solution ``v_o = 0`` exists beside the sliding one
    whatever the forces: the wedging condition.
    """
    gens = np.array([g.n_prime + s * g.mu * g.v_f for g in st.contacts for s in (1.0, -1.0)]).T
    target = -(st.damping @ v_t)
    return cone_distance(gens, target) <= 1e-9 * float(np.linalg.norm(target))


def _is_jam(sol: Any) -> bool:
    return all(m in ("stick", "separate") for m in sol.modes) and any(m == "stick" for m in sol.modes)


@dataclass
class _Setup:
    """Everything the QP needs at one contact state."""

    state: ContactState
    v_t: Array
    modes: tuple[str, ...]
    targets: Array
    scenarios: list[Scenario]
    states: list[ContactState]
    f_min: Array
    s_min: Array
    qp: CommandQP | None
    uncertainty: Uncertainty | None = None


def _desired(state: ContactState, p2: Array, speed: float, tol: float) -> tuple[tuple[float, float, float],
                                                                                tuple[str, ...]]:
    """Desired motion ``v_t`` (Props. 5 and 7) and modes."""
    pose = state.pose
    g0, g1, g2 = p2.tolist() if type(p2) is np.ndarray else (float(p2[0]), float(p2[1]), float(p2[2]))
    v_tt = desired_velocity_floats(state.contacts, (pose.x, pose.y, state.rho * pose.phi), (g0, g1, g2), speed, tol=tol)
    return v_tt, desired_modes(state.contacts, v_tt)


def check_well_posed(state: ContactState, modes: tuple[str, ...]) -> None:
    """Raise IllPosedError when no command can give the desired sliding modes a unique outcome: one sliding
    contact not pressed by its own reaction (:func:`synth.commands.qp.build.check_presses`), or two sliding
    contacts that can never be pressed together (:func:`synth.commands.qp.build.check_pair_presses`)."""
    W = state.W
    slides = [k for k, m in enumerate(modes) if SLIDING_SENSE[m] != 0]
    ds: list[vec3.Vec3] = []
    Wds: list[vec3.Vec3] = []
    for k in slides:
        g = state.contacts[k].scalars
        d = vec3.axpy(-SLIDING_SENSE[modes[k]] * g.mu, g.v_f, g.n_prime)
        ds.append(d)
        w0, w1, w2 = (float(x) for x in W @ d)
        Wds.append((w0, w1, w2))
    if len(modes) == 1 and slides:
        npr = state.contacts[0].scalars.n_prime
        check_presses(0, modes[0], vec3.dot(npr, Wds[0]), vec3.norm(npr) * vec3.norm(Wds[0]))
    elif len(modes) == 2 and len(slides) == 2:
        check_pair_presses(state.contacts, ds, Wds)


def _without_prediction(cmd: Command) -> Command:
    return Command(cmd.method, cmd.v_c, cmd.v_t, cmd.v_f, cmd.desired_modes, None, cmd.solver, cmd.details)


def _nominal_command(state: ContactState, p2: Array, speed: float, push: float, beta: tuple[float, ...],
                     force_weight: float, tol: float, solver: str | None, predict: bool) -> Command:
    """The plain single-scenario QP command (the control-rate path): one build, one solve, one KKT check.

    The QP is posed in normalized units (:func:`_units`: velocities by ``max(speed, push)``, forces by
    ``max(diag B) max(speed, push)``), so that its conditioning and its KKT check do not depend on the
    scale of ``B`` or of the lengths. By default (``solver=None``) it is solved at its KKT point on floats,
    certified by the KKT check (:func:`synth.commands.qp.kkt_point.kkt_point`, ``SolverInfo.name`` ``"kkt-point"``),
    and by daqp when that point is not certified; daqp (asked for by name, or as that fallback) gets it from
    :func:`synth.commands.qp.nominal.nominal_parts` straight; other backends get the same QP as a
    :class:`CommandQP` through :func:`solve_qp`.
    """
    v_tt, modes = _desired(state, p2, speed, tol)
    b, v = _units(state, speed, push)
    iv = 1.0 / v
    vtn = (v_tt[0] * iv, v_tt[1] * iv, v_tt[2] * iv)
    Wn = tuple((r[0] * b, r[1] * b, r[2] * b) for r in state.W_rows)  # B^-1 in normalized units
    fast = stacked(solver)  # a backend that takes the stacked arrays (daqp) gets them straight from the lists
    got: tuple[list[float], list[Any], list[float], SolverInfo] | None = None
    xl: list[float] | None
    if solver is None:  # the default: the certified KKT point on floats, daqp when it is not certified
        got = kkt_point(tuple([g.scalars for g in state.contacts]), modes, vtn, push=push * iv,
                        force_weight=force_weight, beta=beta, W_rows=Wn)  # type: ignore[arg-type]
    if got is not None:
        xl, WG, targets, info = got
    elif fast is not None:
        pa = nominal_parts(state, modes, vtn, push=push * iv, force_weight=force_weight, beta=beta,
                           W_rows=Wn)  # type: ignore[arg-type]
        P, q, C, bu, mi, _, WG, targets, scale, PCq, bl, sense = pa
        _, xl, info = fast(P, q, C, bu, bl, sense, mi, scale, 1e-6, pa, PCq, True)
    else:
        qp = build_nominal_qp_floats(state, modes, vtn, push=push * iv, force_weight=force_weight, beta=beta,
                                W_rows=Wn)  # type: ignore[arg-type]
        x, info = solve_qp(qp, solver)
        xl = None if x is None else x.tolist()
        targets = qp.targets.tolist()
        WG = [tuple(-qp.command_map[:, j]) for j in range(3, qp.n)]  # type: ignore[index]
    if xl is None:
        raise SolverError(info.name, "the command QP is infeasible for the nominal contact state")
    vecs, details = assemble(xl, WG, targets, v_tt, modes, b, v)  # v_c = v_o - sum_j (B^-1 G)_j lam_j
    v_c = vecs[0]
    predicted = _forward_predict(state, v_c) if predict else None
    return Command("qp", v_c, vecs[1], vecs[2], modes, predicted, info, details)


def _units(state: ContactState, speed: float, push: float) -> tuple[float, float]:
    """The QP's units: damping ``b = max(diag B)`` and velocity ``v = max(speed, push)``; forces are in
    units of ``b v``. In them every QP synth poses has entries of order one whatever the scale of ``B``
    and of the lengths (geometry enters only through the dimensionless ``n'`` and ``v_f``)."""
    B = state.damping
    return max(float(B[0, 0]), float(B[1, 1]), float(B[2, 2])), max(speed, push)


def _rescaled(cmd: Command, state: ContactState, v: float, b: float, predict: bool) -> Command:
    """A command computed in normalized units (:func:`_units`) in the problem's units, with its forward
    prediction at ``state`` (the problem's units) when ``predict``."""
    f = b * v
    d = dict(cmd.details)
    for key in ("targets", "f_min"):
        if key in d:
            d[key] = [x * f for x in d[key]]
    if "s_min" in d:
        d["s_min"] = [x * v for x in d["s_min"]]
    if "lam" in d:
        d["lam"] = [[x * f for x in row] for row in d["lam"]]
    if d.get("normal_force_margin") is not None:
        d["normal_force_margin"] = d["normal_force_margin"] * f
    v_c = cmd.v_c * v
    return Command(cmd.method, v_c, cmd.v_t * v, cmd.v_f * v, cmd.desired_modes,
                   _forward_predict(state, v_c) if predict else None, cmd.solver, d)


def _setup(state: ContactState, p2: Array, speed: float, push: float, beta: tuple[float, ...],
           uncertainty: Uncertainty | None, force_weight: float, force_margin: float, slide_margin: float,
           tol: float, build: bool = True) -> _Setup:
    """Desired motion and modes, targets, scenarios and their states, margins and (``build``) the full QP."""
    K = len(state.contacts)
    v_tt, modes = _desired(state, p2, speed, tol)
    check_well_posed(state, modes)
    v_t = np.array(v_tt)
    bet = tuple(beta[:K]) if K == 2 else (1.0,) * K
    targets = force_targets(state, modes, push, bet)
    scen = vertex_scenarios(uncertainty, K)
    states: list[ContactState | None] = [state]
    if build:
        states += [perturb_state(state, sc) for sc in scen[1:]]
    else:  # built when needed (_state_at); the QP and the batched forward check read the floats
        states += [None] * (len(scen) - 1)
    robust = len(scen) > 1
    if robust:
        nt = np.array([t for t, (_, c) in zip(targets, force_columns(modes), strict=True) if c == "n"])
        f_min = force_margin * nt
        s_min = np.array([slide_margin * abs(vec3.dot(g.scalars.v_f, v_tt)) for g in state.contacts])
    else:
        f_min = s_min = np.zeros(K)
    qp = build_command_qp(states, modes, v_t, targets, push=push, force_weight=force_weight, f_min=f_min,  # type: ignore[arg-type]
                          s_min=s_min) if build else None  # (with build, every state is there)
    return _Setup(state, v_t, modes, targets, scen, states, f_min, s_min, qp, uncertainty)  # type: ignore[arg-type]


def _state_at(su: _Setup, i: int) -> ContactState:
    """Scenario ``i``'s contact state (built on first use)."""
    st = su.states[i]
    if st is None:
        st = su.states[i] = perturb_state(su.state, su.scenarios[i])
    return st


def _all_states(su: _Setup) -> list[ContactState]:
    """Every scenario's contact state."""
    return [_state_at(su, i) for i in range(len(su.states))]


def _floats(su: _Setup) -> Array:
    """Every scenario's contacts as the forward model's floats, shape ``(7, K, S)``
    (:func:`synth.forward.fast_batch.contact_floats` of :func:`synth.certify.scenarios.vertex_contacts`)."""
    nx, ny, rx, ry, mu = vertex_contacts(su.state, su.uncertainty)
    rho = np.array([g.rho for g in su.state.contacts], dtype=float)[:, None]
    return contact_floats(nx, ny, rx, ry, rho, mu)


def _reduced(su: _Setup, cs: Array, push: float, force_weight: float, solver: str | None) -> ReducedMarginQP | None:
    """The margin QP of ``su`` in reduced variables (:mod:`synth.commands.qp.margin2`), or None; ``cs``: the
    scenarios' contact floats (:func:`_floats`)."""
    return reduced_margin_qp(cs.transpose(2, 1, 0), su.state.W, su.modes, su.v_t, su.targets, push=push,
                             force_weight=force_weight, f_min=su.f_min, s_min=su.s_min, directions=_SPHERE,
                             solver=solver)


def _solve(su: _Setup, extra_G: Array, extra_h: Array, solver: str | None,
           use_margin: bool) -> tuple[Array | None, SolverInfo, float | None]:
    """Solve the command QP (with extra rows); with ``use_margin`` first maximize the smallest normal force
    ``lam_n >= lam_ref * tau`` with the nominal motion held at ``v_t`` (phase 1), then minimize the QP's
    objective keeping ``tau >= 0.98 tau*`` (phase 2)."""
    assert su.qp is not None
    if not use_margin:
        x, info = solve_qp(_with_rows(su.qp, extra_G, extra_h), solver)
        return x, info, None
    lam_ref = float(np.max(np.abs(su.targets)))
    qm = _with_rows(_add_margin_variable(su.qp, lam_ref), extra_G, extra_h)
    n = qm.n
    q1 = np.zeros(n)
    q1[-1] = -1.0
    # phase 1 keeps the nominal motion at v_t, so that the force is not bought with speed
    V0 = qm.velocity_maps[0]
    ph1 = replace(qm, P=1e-3 * np.eye(n), q=q1, A=np.vstack([qm.A, V0]), b=np.concatenate([qm.b, su.v_t]))
    x1, info = solve_qp(ph1, solver)
    if x1 is None:
        return None, info, None
    tau = float(x1[-1])
    row = np.zeros((1, n))
    row[0, -1] = -1.0
    qm2 = _with_rows(replace(qm, P=qm.P + 1e-9 * np.eye(n)), row, np.array([-0.98 * tau]))
    x2, info = solve_qp(qm2, solver)
    return (None if x2 is None else x2[:-1]), info, tau * lam_ref


def _budget_rows(state: ContactState, su: _Setup, push: float, robust: bool, use_margin: bool) -> tuple[Array, Array]:
    """The rows ``G x <= h`` that bound what a robust or margin-maximizing command may spend: the push budget
    ``|B^-1 g_nominal| <= push`` (a robust command may shift the forces, not grow them without bound to cover a
    large set, which would run the nominal plant far faster than ``v_t``), and for one contact under uncertainty
    the command itself, ``|v_c - v_t| <= push`` (the closed form's ``|v_f| = push``). Two contacts already hold
    the nominal motion at ``v_t`` while they maximize the margin (a second budget there makes the active set
    degenerate). Empty for the plain nominal QP."""
    if not (use_margin or robust):
        return np.zeros((0, 3)), np.zeros(0)
    Gnom, _ = reaction_columns(su.states[0], su.modes)
    W: Array = np.asarray(np.linalg.inv(state.damping), dtype=float)
    extra_G, extra_h = _push_budget(W, Gnom, push)
    if robust and len(state.contacts) == 1:
        cG = np.zeros((_SPHERE.shape[0], extra_G.shape[1]))
        cG[:, :3] = _SPHERE
        extra_G = np.vstack([extra_G, cG])
        extra_h = np.concatenate([extra_h, push + _SPHERE @ su.v_t])
    return extra_G, extra_h


def feasible_fraction(state: ContactState, p2: Array, uncertainty: Uncertainty, *, speed: float, push: float,
                      beta: tuple[float, ...] = (1.0, 1.0), solver: str | None = None, force_weight: float = 0.1,
                      force_margin: float = 0.2, slide_margin: float = 0.2, tol: float = 1e-12,
                      iterations: int = 20) -> float:
    """Largest ``s`` in ``[0, 1]`` for which the scenario constraints over ``uncertainty.scaled(s)`` can be met
    (bisection on the feasibility of the robust QP :func:`synthesize_from_state` poses, its budgets included)."""
    mu_nom = float(state.contacts[0].mu)
    lo, hi = 0.0, 1.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        su = _setup(state, p2, speed, push, beta, uncertainty.scaled(mid, mu_nom), force_weight, force_margin,
                    slide_margin, tol, build=False)
        robust = len(su.scenarios) > 1
        use_margin = robust and len(state.contacts) == 2
        red = _reduced(su, _floats(su), push, force_weight, solver) if use_margin and _REDUCE[0] else None
        if red is not None:
            x, _, _ = red.solve(np.zeros((0, 3)), np.zeros(0))
        else:
            su.qp = build_command_qp(_all_states(su), su.modes, su.v_t, su.targets, push=push,
                                     force_weight=force_weight, f_min=su.f_min, s_min=su.s_min)
            extra_G, extra_h = _budget_rows(state, su, push, robust, use_margin)
            x, _, _ = _solve(su, extra_G, extra_h, solver, use_margin)
        if x is None:
            hi = mid
        else:
            lo = mid
    return lo


def synthesize_from_state(state: ContactState, p2: Array, *, speed: float, push: float,
                          beta: tuple[float, ...] = (1.0, 1.0), uncertainty: Uncertainty | None = None,
                          solver: str | None = None, maximize_margin: bool | None = None, force_weight: float = 0.1,
                          force_margin: float = 0.2, slide_margin: float = 0.2, tol: float = 1e-12,
                          predict: bool = True, require_unique: bool = True) -> Command:
    """QP command at a prepared contact state (see :func:`synthesize`)."""
    K = len(state.contacts)
    nominal = uncertainty is None or len(vertex_scenarios(uncertainty, K)) == 1
    if nominal and not maximize_margin and (K == 1 or maximize_margin is False):  # the control-rate case
        return _nominal_command(state, p2, speed, push, beta, force_weight, tol, solver, predict)
    # every other QP is posed in normalized units (see _units), then brought back
    b, v = _units(state, speed, push)
    try:
        cmd = _synthesize_normalized(state.with_damping_scaled(1.0 / b), p2, speed=speed / v, push=push / v,
                                     beta=beta, uncertainty=uncertainty, solver=solver,
                                     maximize_margin=maximize_margin, force_weight=force_weight,
                                     force_margin=force_margin, slide_margin=slide_margin, tol=tol,
                                     require_unique=require_unique, check_outcome=predict)
    except InfeasibleError as exc:
        if exc.command is not None:
            exc.command = _rescaled(exc.command, state, v, b, predict)
        raise
    return _rescaled(cmd, state, v, b, predict)


def _synthesize_normalized(state: ContactState, p2: Array, *, speed: float, push: float, beta: tuple[float, ...],
                           uncertainty: Uncertainty | None, solver: str | None, maximize_margin: bool | None,
                           force_weight: float, force_margin: float, slide_margin: float, tol: float,
                           require_unique: bool, check_outcome: bool = True) -> Command:
    """:func:`synthesize_from_state` in normalized units (``max(diag B) = 1``, ``max(speed, push) = 1``), without
    the command's prediction (the caller makes it in the problem's units). ``check_outcome``: check the
    outcome at every scenario with the forward model where the method can use it (margin maximization)."""
    K = len(state.contacts)
    nominal = uncertainty is None or len(vertex_scenarios(uncertainty, K)) == 1
    if maximize_margin is None and (K != 2 or not nominal):
        maximize_margin = False  # the plain QP (robust two-contact problems maximize the margin anyway)
    if maximize_margin is None:
        # two nominal contacts: the plain QP, kept unless its forward outcome is ambiguous (it could also jam)
        cmd = _nominal_command(state, p2, speed, push, beta, force_weight, tol, solver, True)
        if cmd.predicted is None or cmd.predicted.status != "ambiguous":
            return _without_prediction(cmd)
        # two contacts whose nominal command can also jam: look for one with a unique outcome
        try:
            better = _synthesize_normalized(state, p2, speed=speed, push=push, beta=beta, uncertainty=uncertainty,
                                            solver=solver, maximize_margin=True, force_weight=force_weight,
                                            force_margin=force_margin, slide_margin=slide_margin, tol=tol,
                                            require_unique=True)
        except InfeasibleError as exc:
            v_split = unique_force_split(state, cmd.v_t, cmd.desired_modes, push)
            if v_split is None:
                cmd.details["ambiguous"] = str(exc)
                return _without_prediction(cmd)
            why_split = ("the nominal command's outcome was ambiguous and the margin QP could not exclude the "
                         "alternative: the least push split of the two reactions whose outcome is unique "
                         "(synth.commands.qp.split)")
            split_details: dict[str, Any] = {"force_split": why_split, "margin_qp": str(exc)}
            return Command("qp", v_split, cmd.v_t, v_split - cmd.v_t, cmd.desired_modes, None, cmd.solver,
                           split_details)
        better.details["auto_margin"] = "the nominal command's outcome was ambiguous (it could also jam)"
        return better
    robust = not nominal
    use_margin = maximize_margin or (robust and K == 2)  # True unless one contact under uncertainty
    su = _setup(state, p2, speed, push, beta, uncertainty, force_weight, force_margin, slide_margin, tol,
                build=False)
    cs = _floats(su) if use_margin and K == 2 and _REDUCE[0] else None
    red = None if cs is None else _reduced(su, cs, push, force_weight, solver)
    if red is None:
        su.qp = build_command_qp(_all_states(su), su.modes, su.v_t, su.targets, push=push,
                                 force_weight=force_weight, f_min=su.f_min, s_min=su.s_min)
    codes = tuple(_CODES.get(m, 0) for m in su.modes)
    cut_0 = np.zeros((0, 3))
    details: dict[str, Any] = {"scenarios": len(su.scenarios), "targets": su.targets.tolist(),
                               "f_min": su.f_min.tolist(), "s_min": su.s_min.tolist(), "robust": robust}
    extra_G, extra_h = _budget_rows(state, su, push, robust, use_margin) if red is None else (cut_0, cut_0[:, 0])
    cut_v = np.zeros((0, 3))
    cut_h = np.zeros(0)
    check = use_margin and (check_outcome or require_unique)
    bad: list[tuple[Scenario, list[list[str]]]] = []
    x: Array | None = None
    why = ""
    for attempt in range(5):
        if red is not None:
            x_new, info, margin = red.solve(cut_v, cut_h)
        else:
            x_new, info, margin = _solve(su, extra_G, extra_h, solver, use_margin)
        if x_new is None:
            if attempt > 0:
                why = "excluding the jammed outcome is infeasible within the push budget"
            break
        x = x_new
        details["normal_force_margin"] = margin
        if not check:
            break
        v_c = x[:3]
        bad = []
        cuts = []
        # the scenarios where the batched fast path is sure of the desired unique outcome need no predict
        sure = (unique_sliding(cs, su.state.damping, v_c, (codes[0], codes[-1])) if cs is not None
                and len(codes) == 2 and _forward.DEFAULT_METHOD == "auto"
                else np.zeros(len(su.scenarios), dtype=bool)).tolist()
        for i, sc in enumerate(su.scenarios):
            if sure[i]:
                continue
            st = _state_at(su, i)
            pred = _forward_predict(st, v_c)
            if pred.status == "unique" and tuple(pred.solutions[0].modes) == su.modes:
                continue
            bad.append((sc, [list(s.modes) for s in pred.solutions]))
            if any(_is_jam(s) for s in pred.solutions):
                if _jam_inevitable(st, su.v_t):
                    why = (f"at mu={sc.mu}, theta={sc.theta}, delta={sc.delta}, -B v_t lies inside the combined "
                           "friction cone of the contacts (wedging): every command that slides at v_t can also jam")
                    continue
                h = _jam_facet(st, v_c)
                if h is not None:
                    cuts.append((-(h @ st.damping), -0.01 * float(np.linalg.norm(st.damping @ su.v_t))))
        if not bad or not cuts or why:
            break
        cut_v = np.vstack([cut_v, np.array([r for r, _ in cuts])])
        cut_h = np.concatenate([cut_h, [hv for _, hv in cuts]])
        if red is None:
            cut_G = np.zeros((len(cuts), extra_G.shape[1]))
            cut_G[:, :3] = np.array([r for r, _ in cuts])
            extra_G = np.vstack([extra_G, cut_G])
            extra_h = np.concatenate([extra_h, [hv for _, hv in cuts]])
    if x is None:
        if robust and uncertainty is not None:
            frac = feasible_fraction(state, p2, uncertainty, speed=speed, push=push, beta=beta, solver=solver,
                                     force_weight=force_weight, force_margin=force_margin,
                                     slide_margin=slide_margin, tol=tol)
            best = uncertainty.scaled(frac, float(state.contacts[0].mu))
            largest = {"fraction": frac, "mu": best.mu, "normal_angle": best.normal_angle,
                       "position": best.position}
            raise InfeasibleError(
                "no command keeps the desired modes (" + ", ".join(su.modes) + ") over the whole uncertainty set "
                f"(mu {uncertainty.mu}, normal angle +-{uncertainty.normal_angle:g} rad, position "
                f"+-{uncertainty.position:g}); the largest set that can be met is {frac:.3g} of it: "
                f"mu {best.mu}, normal_angle {best.normal_angle:.4g}, position {best.position:.4g}", largest)
        raise SolverError(info.name, "the command QP is infeasible for the nominal contact state")
    v_c = x[:3]
    if su.qp is None:
        details["lam"] = (red.L @ v_c).tolist()  # type: ignore[union-attr]
    else:
        details["lam"] = [[float(x[c.index]) for c in su.qp.columns if c.s == s] for s in range(len(su.states))]
    cmd = Command("qp", v_c, su.v_t, v_c - su.v_t, su.modes, None, info, details)
    if check:
        details["ambiguous_scenarios"] = len(bad)
        if bad and require_unique:
            sc, alts = bad[0]
            raise InfeasibleError(
                f"the command cannot be made unique under the forward model: at {len(bad)} of {len(su.scenarios)} "
                f"scenarios the outcome is not only the desired modes {list(su.modes)} (first: mu={sc.mu}, "
                f"theta={sc.theta}, delta={sc.delta} gives {alts}): " + (why or "the alternative outcome could not "
                "be excluded"), command=cmd)
    return cmd


