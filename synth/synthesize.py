"""The QP synthesizer: ``synthesize(problem) -> Command``.

Nominal problems get the QP of :mod:`synth.qp` over one scenario; problems with
``[uncertainty]`` get it over every vertex of the uncertainty box with minimum normal-force and
sliding-speed margins. Two contacts under uncertainty (or ``maximize_margin=True``) first choose
the force split and the push that maximize the smallest normal force, within a push budget
``|B^-1 g| <= push``, and exclude commands that can also jam (both contacts sticking at
``v_o = 0``) by keeping ``-B v_c`` outside the combined friction cone.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .command import Command, SolverInfo, desired_modes, desired_velocity, sliding_sense
from .errors import IllPosedError, InfeasibleError, SolverError
from .problem import ContactSpec, Pose, Problem, Uncertainty
from .qp import CommandQP, build_command_qp, force_targets, solve_qp
from .scenarios import perturb_state, vertex_scenarios
from .state import ContactState, contact_state

Array = NDArray[np.float64]


def _fibonacci_sphere(n: int) -> Array:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    a = np.pi * (1 + 5**0.5) * i
    return np.column_stack((r * np.cos(a), r * np.sin(a), z))


_SPHERE = _fibonacci_sphere(400)


def _with_rows(qp: CommandQP, G_rows: list[Array], h_vals: list[float]) -> CommandQP:
    if not G_rows:
        return qp
    return replace(qp, G=np.vstack([qp.G] + [np.atleast_2d(r) for r in G_rows]), h=np.concatenate([qp.h, h_vals]))


def _add_margin_variable(qp: CommandQP) -> CommandQP:
    """Append variable ``t`` with ``lam_n >= t`` for every normal force."""
    n = qp.n
    P = np.zeros((n + 1, n + 1))
    P[:n, :n] = qp.P
    q = np.concatenate([qp.q, [0.0]])
    G = np.hstack([qp.G, np.zeros((qp.G.shape[0], 1))])
    A = np.hstack([qp.A, np.zeros((qp.A.shape[0], 1))])
    rows = []
    for c in qp.columns:
        if c.kind == "n":
            r = np.zeros(n + 1)
            r[c.index] = -1.0
            r[n] = 1.0
            rows.append(r)
    G = np.vstack([G, np.array(rows)])
    h = np.concatenate([qp.h, np.zeros(len(rows))])
    V = [np.hstack([v, np.zeros((3, 1))]) for v in qp.velocity_maps]
    return replace(qp, P=P, q=q, G=G, h=h, A=A, velocity_maps=V)


def _push_budget_rows(qp: CommandQP, W: Array, Gnom: Array, start: int, push: float) -> tuple[list[Array], list[float]]:
    """Polyhedral outer approximation of ``|W G lam^nominal| <= push`` (400 directions)."""
    rows, vals = [], []
    m = Gnom.shape[1]
    for a in _SPHERE:
        r = np.zeros(qp.n)
        r[start:start + m] = a @ W @ Gnom
        rows.append(r)
        vals.append(push)
    return rows, vals


def _jam_facet(st: ContactState, v_c: Array) -> Array | None:
    """Normal ``h`` (unit) of the facet of the combined friction cone ``K`` that ``-B v_c`` is
    closest to crossing, or None when ``K`` spans no proper cone."""
    gens = [g.n_prime + s * g.mu * g.v_f for g in st.contacts for s in (1.0, -1.0)]
    Bv = st.damping @ v_c
    best = None
    for i in range(len(gens)):
        for j in range(i + 1, len(gens)):
            h = np.cross(gens[i], gens[j])
            nh = float(np.linalg.norm(h))
            if nh < 1e-12:
                continue
            h = h / nh
            d = np.array([h @ e for e in gens])
            if np.all(d >= -1e-9):
                pass
            elif np.all(d <= 1e-9):
                h = -h
            else:
                continue
            score = float(h @ Bv)
            if best is None or score > best[0]:
                best = (score, h)
    return None if best is None else best[1]


def _solution_has_modes(pred: Any, modes: tuple[str, ...]) -> bool:
    return any(tuple(s.modes) == tuple(modes) for s in pred.solutions)


def _is_jam(sol: Any) -> bool:
    return all(m in ("stick", "separate") for m in sol.modes) and any(m == "stick" for m in sol.modes)


def synthesize_from_state(state: ContactState, p2: Array, *, speed: float, push: float,
                          beta: tuple[float, float] = (1.0, 1.0), uncertainty: Uncertainty | None = None,
                          solver: str | None = None, maximize_margin: bool = False, force_weight: float = 0.1,
                          force_margin: float = 0.2, slide_margin: float = 0.2, tol: float = 1e-12,
                          predict: bool = True, require_unique: bool = True) -> Command:
    """QP command at a prepared contact state (see :func:`synthesize`)."""
    K = len(state.contacts)
    p1 = state.pose.generalized(state.rho)
    v_t = desired_velocity(state.contacts, p1, p2, speed, tol=tol)
    modes = desired_modes(state.contacts, v_t)
    for k, (g, m) in enumerate(zip(state.contacts, modes, strict=True)):
        sig = sliding_sense(m)
        if sig != 0:
            d = g.n_prime - sig * g.mu * g.v_f
            if float(g.n_prime @ np.linalg.solve(state.damping, d)) <= 0:
                raise IllPosedError(f"contact {k}: sliding {m} is ill-posed: n'^T B^-1 (n' - sigma mu v_f) <= 0, "
                                    "pushing along the cone edge does not press the contact")
    bet = tuple(beta[:K]) if K == 2 else (1.0,) * K
    targets = force_targets(state, modes, push, bet)
    scen = vertex_scenarios(uncertainty, K)
    states = [perturb_state(state, sc) for sc in scen]
    robust = len(scen) > 1
    nt = [t for t, c in zip(targets, _kinds(modes), strict=True) if c == "n"]
    f_min = force_margin * np.array(nt) if robust else np.zeros(K)
    s_min = np.array([slide_margin * abs(float(g.v_f @ v_t)) for g in state.contacts]) if robust else np.zeros(K)
    qp = build_command_qp(states, modes, v_t, targets, push=push, force_weight=force_weight, f_min=f_min, s_min=s_min)
    details: dict[str, Any] = {"scenarios": len(scen), "targets": targets.tolist(), "f_min": f_min.tolist(),
                               "s_min": s_min.tolist(), "robust": robust}
    use_margin = maximize_margin or (robust and K == 2)
    W: Array = np.asarray(np.linalg.inv(state.damping), dtype=float)
    extra_rows: list[Array] = []
    extra_h: list[float] = []
    if use_margin:
        from .qp import reaction_columns

        Gnom, _ = reaction_columns(states[0], modes)
        rows, vals = _push_budget_rows(qp, W, Gnom, 3, push)
        extra_rows, extra_h = rows, vals
    info: SolverInfo | None = None
    x: Array | None = None
    for _attempt in range(6):
        if use_margin:
            qm = _add_margin_variable(qp)
            qm = _with_rows(qm, [np.concatenate([r, [0.0]]) for r in extra_rows], extra_h)
            P1 = 1e-9 * np.eye(qm.n)
            q1 = np.zeros(qm.n)
            q1[-1] = -1.0
            x1, info = solve_qp(replace(qm, P=P1, q=q1), solver)
            if x1 is None:
                break
            tstar = float(x1[-1])
            details["normal_force_margin"] = tstar
            qm2 = replace(qm, P=qm.P + 1e-9 * np.eye(qm.n))
            row = np.zeros(qm.n)
            row[-1] = -1.0
            qm2 = _with_rows(qm2, [row], [-0.98 * tstar])
            x2, info = solve_qp(qm2, solver)
            x = None if x2 is None else x2[:-1]
        else:
            x, info = solve_qp(_with_rows(qp, extra_rows, extra_h), solver)
        if x is None:
            break
        v_c = x[:3]
        if not (use_margin and require_unique):
            break
        added = False
        for st in states:
            from .forward import predict as fp

            pred = fp(st, v_c)
            if pred.status == "ambiguous" and any(_is_jam(s) for s in pred.solutions):
                h = _jam_facet(st, v_c)
                if h is not None:
                    r = np.zeros(qp.n)
                    r[:3] = -(h @ st.damping)
                    extra_rows.append(r)
                    extra_h.append(-0.05 * float(np.linalg.norm(st.damping @ v_c)))
                    added = True
        if not added:
            break
    if x is None:
        assert info is not None
        if robust and uncertainty is not None:
            largest = _largest_feasible(state, p2, uncertainty, speed=speed, push=push, beta=beta, solver=solver,
                                        force_weight=force_weight, force_margin=force_margin,
                                        slide_margin=slide_margin, tol=tol)
            raise InfeasibleError(
                "no command keeps the desired modes (" + ", ".join(modes) + ") over the whole uncertainty set "
                f"(mu {uncertainty.mu}, normal angle +-{uncertainty.normal_angle:g} rad, position "
                f"+-{uncertainty.position:g}); the largest set that can be met is {largest['fraction']:.3g} of it: "
                f"mu {largest['mu']}, normal_angle {largest['normal_angle']:.4g}, position {largest['position']:.4g}",
                largest)
        raise SolverError(info.name, "the command QP is infeasible for the nominal contact state")
    v_c = x[:3]
    lam_by_s = []
    for s in range(len(states)):
        lam_by_s.append([float(x[c.index]) for c in qp.columns if c.s == s])
    details["lam"] = lam_by_s
    predicted = None
    if predict:
        from .forward import predict as fp

        predicted = fp(state, v_c)
        if use_margin:
            amb = []
            for sc, st in zip(scen, states, strict=True):
                pr = fp(st, v_c)
                if pr.status != "unique" or not _solution_has_modes(pr, modes):
                    amb.append((sc, [list(s.modes) for s in pr.solutions]))
            details["ambiguous_scenarios"] = len(amb)
            if amb and require_unique:
                sc, alts = amb[0]
                err = InfeasibleError(
                    f"the command cannot be made unique under the forward model: at {len(amb)} of {len(scen)} "
                    f"scenarios the outcome is not only the desired modes {list(modes)} (first: mu={sc.mu}, "
                    f"theta={sc.theta}, delta={sc.delta} gives {alts}); the jamming cone cannot be avoided within "
                    "the push budget")
                raise err
    return Command("qp", v_c, v_t, v_c - v_t, modes, predicted, info, details)


def _kinds(modes: tuple[str, ...]) -> list[str]:
    out = []
    for m in modes:
        out.append("n")
        if sliding_sense(m) == 0:
            out.append("t")
    return out


def _largest_feasible(state: ContactState, p2: Array, u: Uncertainty, **kw: Any) -> dict[str, Any]:
    mu_nom = float(state.contacts[0].mu)
    lo, hi = 0.0, 1.0
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        try:
            synthesize_from_state(state, p2, uncertainty=u.scaled(mid, mu_nom), predict=False, **kw)
            lo = mid
        except (InfeasibleError, SolverError):
            hi = mid
    best = u.scaled(lo, mu_nom)
    return {"fraction": lo, "mu": best.mu, "normal_angle": best.normal_angle, "position": best.position}


def synthesize(problem: Problem, solver: str | None = None, *, nominal: bool = False, maximize_margin: bool = False,
               pose: Pose | None = None, contacts: tuple[ContactSpec, ...] | None = None, force_weight: float = 0.1,
               force_margin: float = 0.2, slide_margin: float = 0.2, predict: bool = True,
               require_unique: bool = True) -> Command:
    """The QP command for ``problem`` at ``pose`` (default: the start).

    Parameters
    ----------
    problem : Problem
        The problem (contacts, damping, command, uncertainty).
    solver : str, optional
        qpsolvers backend name (default ``"daqp"``).
    nominal : bool
        Ignore ``[uncertainty]``.
    maximize_margin : bool
        Choose the force split and push to maximize the smallest normal force (always on for two
        contacts under uncertainty).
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

    Returns
    -------
    Command
        ``method == "qp"``, with the solver's status and residuals and the forward prediction.

    Raises
    ------
    IllPosedError, InfeasibleError, SolverError
    """
    state = contact_state(problem, pose, contacts)
    if not 1 <= len(state.contacts) <= 2:
        raise IllPosedError(f"{problem.path}: the synthesizer needs one or two contacts, this situation has "
                            f"{len(state.contacts)}")
    c = problem.command
    return synthesize_from_state(state, problem.p2, speed=c.speed, push=c.push, beta=c.beta,
                                 uncertainty=None if nominal else problem.uncertainty, solver=solver,
                                 maximize_margin=maximize_margin, force_weight=force_weight,
                                 force_margin=force_margin, slide_margin=slide_margin, tol=problem.tol,
                                 predict=predict, require_unique=require_unique)
