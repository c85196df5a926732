"""The two-contact margin QP in reduced variables (synth.commands.qp.margin2) is the full scenario QP, solved faster."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from synth import load_problem
from synth.certify.scenarios import perturb_state, vertex_scenarios
from synth.commands.controller import Controller
from synth.commands.qp import tracking
from synth.commands.qp.backends import solve_qp
from synth.commands.qp.build import build_command_qp, force_targets, reaction_columns
from synth.commands.qp.margin2 import RCOND_MIN, reduced_margin_qp
from synth.commands.result import Command
from synth.errors import InfeasibleError, SynthError
from synth.forward import predict
from synth.forward.fast_batch import unique_sliding
from synth.geometry.state import ContactState
from synth.model.problem import Pose, Uncertainty

ROOT = Path(__file__).resolve().parents[2]
TWO = ["peg-in-hole-two-contacts", "peg-in-hole-wedging-mu1", "peg-in-hole-rotated-20deg", "box-on-table",
       "square-between-two-corners", "box-on-slope-30deg"]


def _case(rng: np.random.Generator) -> tuple[ContactState, np.ndarray, dict, Uncertainty]:
    """A two-contact state of a shipped problem at a jittered pose, with a random SPD damping (scale 1e-3..1e3),
    a goal moved at random and a random uncertainty set."""
    pr = load_problem(ROOT / "problems" / f"{TWO[int(rng.integers(len(TWO)))]}.toml")
    ctl = Controller(pr, "qp", robust=False)
    j = rng.uniform(-1e-3, 1e-3, 3) * np.array([pr.size, pr.size, 1.0 / pr.size])
    st = ctl.state(Pose(pr.start.x + j[0], pr.start.y + j[1], pr.start.phi + j[2]))
    A = rng.normal(size=(3, 3))
    B = (A @ A.T + rng.uniform(0.05, 1.0) * np.eye(3)) * 10.0 ** rng.uniform(-3, 3)
    state = ContactState(st.contacts, B, st.pose, st.rho)
    p2 = np.asarray(pr.p2, dtype=float) + rng.normal(size=3) * 0.2 * pr.size * rng.integers(0, 2)
    mu0 = float(st.contacts[0].mu)
    mu = None if rng.uniform() < 0.3 else (mu0 * rng.uniform(0.5, 1.0), mu0 * rng.uniform(1.0, 1.6))
    unc = Uncertainty(mu, float(rng.uniform(0, 0.02)), float(rng.uniform(0, 0.004) * pr.size))
    c = pr.command
    kw = {"speed": c.speed, "push": c.push, "beta": c.beta}
    return state, p2, kw, unc


def _outcome(state, p2, kw, unc, reduce: bool):
    tracking._REDUCE[0] = reduce
    try:
        return tracking.synthesize_from_state(state, p2, uncertainty=unc, **kw)
    except SynthError as exc:
        return exc
    finally:
        tracking._REDUCE[0] = True


def _full_phase2(state, p2, kw, unc):
    """The full QP's phase 2 of the first attempt (normalized units), phase 1's solution and the velocity unit, or
    None when phase 1 is infeasible."""
    b, v = tracking._units(state, kw["speed"], kw["push"])
    st = state.with_damping_scaled(1.0 / b)
    su = tracking._setup(st, p2, kw["speed"] / v, kw["push"] / v, kw["beta"], unc, 0.1, 0.2, 0.2, 1e-12)
    G, h = tracking._budget_rows(st, su, kw["push"] / v, True, True)
    lr = float(np.max(np.abs(su.targets)))
    qm = tracking._with_rows(tracking._add_margin_variable(su.qp, lr), G, h)
    n = qm.n
    q1 = np.zeros(n)
    q1[-1] = -1.0
    V0 = qm.velocity_maps[0]
    ph1 = replace(qm, P=1e-3 * np.eye(n), q=q1, A=np.vstack([qm.A, V0]), b=np.concatenate([qm.b, su.v_t]))
    x1, _ = solve_qp(ph1)
    if x1 is None:
        return None
    row = np.zeros((1, n))
    row[0, -1] = -1.0
    qm2 = tracking._with_rows(replace(qm, P=qm.P + 1e-9 * np.eye(n)), row, np.array([-0.98 * x1[-1]]))
    return qm2, x1, v, b * v


def _feasible(qp, x) -> bool:
    scale = max(1.0, float(np.max(np.abs(x))))
    return bool(np.max(qp.G @ x - qp.h) <= 1e-9 * scale and np.max(np.abs(qp.A @ x - qp.b)) <= 1e-9 * scale)


def _full_phase2_is_feasible(case) -> bool:
    """Whether the full QP's phase 2 (first attempt) is feasible: phase 1's solution satisfies its rows."""
    got = _full_phase2(*case)
    return got is not None and _feasible(got[0], got[1])


def _kkt_point_of_full_qp(a, case) -> bool:
    """Whether ``a``'s solution (normalized, tau = 0.98 tau*) is a KKT point of the full phase-2 QP (first attempt):
    feasible to 1e-9 and stationary, ``P x + q + A' mu = 0`` with ``mu >= 0`` on the active inequality rows, to 1e-7
    (the multipliers by bounded least squares). The full QP is strictly convex: that point is its optimum."""
    got = _full_phase2(*case)
    if got is None:
        return False
    qm2, x1, v, f = got
    x = np.concatenate([a.v_c / v, np.ravel(a.details["lam"]) / f, [0.98 * x1[-1]]])
    if not _feasible(qm2, x):
        return False
    g = qm2.P @ x + qm2.q
    r = qm2.G @ x - qm2.h
    act = np.flatnonzero(r > -1e-7 * max(1.0, float(np.max(np.abs(x)))))
    A = np.vstack([qm2.A, qm2.G[act]])
    me = qm2.A.shape[0]
    lb = np.concatenate([np.full(me, -np.inf), np.zeros(act.size)])
    sol = lsq_linear(A.T, -g, bounds=(lb, np.full(lb.size, np.inf)), method="bvls")
    scale = max(1.0, float(np.max(np.abs(qm2.q))), float(np.max(np.abs(g - qm2.q))))
    return bool(np.max(np.abs(A.T @ sol.x + g)) <= 1e-7 * scale)


def _same_command(a, b, case) -> None:
    """``a`` (reduced) equals ``b`` (full) to 1e-9 relative; or, where the two differ (the full solve's KKT
    tolerance is 1e-6), ``a`` is the full QP's optimum by its own KKT conditions (:func:`_kkt_point_of_full_qp`)."""
    scale = float(np.max(np.abs(b.v_c)))
    if np.max(np.abs(a.v_c - b.v_c)) > 1e-9 * scale:
        assert np.max(np.abs(a.v_c - b.v_c)) <= 1e-4 * scale, (a.v_c, b.v_c)
        assert _kkt_point_of_full_qp(a, case), (a.v_c, b.v_c, a.solver, b.solver)
        return
    assert (a.predicted is None) == (b.predicted is None)
    if a.predicted is not None:
        assert a.predicted.status == b.predicted.status
        assert [s.modes for s in a.predicted.solutions] == [s.modes for s in b.predicted.solutions]
    ma, mb = a.details.get("normal_force_margin"), b.details.get("normal_force_margin")
    assert (ma is None) == (mb is None)
    if ma is not None:
        assert abs(ma - mb) <= 1e-9 * max(abs(mb), max(abs(x) for x in b.details["targets"]))
    la, lb = np.array(a.details["lam"]), np.array(b.details["lam"])
    assert la.shape == lb.shape and np.max(np.abs(la - lb)) <= 1e-9 * max(1e-300, float(np.max(np.abs(lb))))


def _compare(n: int, seed: int) -> tuple[int, int]:
    """Compare ``n`` random cases; (cases with a command, cases where only the full QP's solve failed)."""
    rng = np.random.default_rng(seed)
    done = false_infeasible = after_cuts = 0
    for _ in range(n):
        state, p2, kw, unc = _case(rng)
        a = _outcome(state, p2, kw, unc, True)
        b = _outcome(state, p2, kw, unc, False)
        if type(a) is not type(b) or (isinstance(b, InfeasibleError) and b.command is None
                                      and getattr(a, "command", None) is not None):
            # daqp reports the full phase 2 infeasible although phase 1's solution satisfies it: a solver failure
            # of the full QP that the reduced one does not have
            assert isinstance(a, Command | InfeasibleError) and isinstance(b, InfeasibleError), (a, b)
            assert _full_phase2_is_feasible((state, p2, kw, unc))
            false_infeasible += 1
            continue
        if isinstance(b, SynthError):
            ca, cb = getattr(a, "command", None), getattr(b, "command", None)
            assert (ca is None) == (cb is None)
            if cb is not None:
                if str(a).split(":")[0] != str(b).split(":")[0]:
                    raise AssertionError((a, b))
                try:
                    _same_command(ca, cb, (state, p2, kw, unc))
                except AssertionError:
                    # both failed to exclude the alternative outcome after jam cuts (the commands attached to the
                    # errors come from QPs with cuts, whose active sets are degenerate): the same failure
                    assert ca.details["ambiguous_scenarios"] > 0 and cb.details["ambiguous_scenarios"] > 0
                    after_cuts += 1
            continue
        _same_command(a, b, (state, p2, kw, unc))
        done += 1
    assert after_cuts <= 0.01 * n, after_cuts
    return done, false_infeasible


def test_reduced_margin_qp_gives_the_full_qps_command_on_random_states():
    """On random two-contact states, dampings and uncertainty sets the reduced QP's command, margin, forces and
    forward outcome equal the full QP's (1e-9 relative), and so does every error."""
    done, false_infeasible = _compare(10, 0)
    assert done >= 4 and false_infeasible <= 2


@pytest.mark.slow
def test_reduced_margin_qp_gives_the_full_qps_command_on_thousands_of_states():
    """As above, on 1,500 random cases."""
    done, false_infeasible = _compare(1500, 1)
    assert done >= 300 and false_infeasible <= 0.25 * done  # 143 of 1,296 on this seed


def _frames_and_qp():
    """The robust peg-in-hole setup: its scenario states, its full QP and the reduction."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    st = Controller(pr, "qp", robust=False).state(pr.start)
    state = st.with_damping_scaled(1.0)
    modes = ("slide+", "slide-")
    unc = pr.uncertainty
    states = [state] + [perturb_state(state, sc) for sc in vertex_scenarios(unc, 2)[1:]]
    v_t = np.array([0.01, -0.49, 0.02])
    targets = force_targets(state, modes, 0.5, (1.0, 2.0))
    f_min, s_min = 0.2 * targets, np.array([0.01, 0.02])
    full = build_command_qp(states, modes, v_t, targets, push=0.5, force_weight=0.1, f_min=f_min, s_min=s_min)
    frames = np.stack([s.frame_rows for s in states])
    red = reduced_margin_qp(frames, state.W, modes, v_t, targets, push=0.5, force_weight=0.1, f_min=f_min,
                            s_min=s_min, directions=tracking._SPHERE, solver=None)
    assert red is not None
    return states, full, red, v_t


def test_reduced_forces_hold_every_scenarios_contacts():
    """``lam^s = L_s v_c`` makes the full QP's equality rows (``n'_sk . v_o^s = 0``) hold for any command."""
    _, full, red, _ = _frames_and_qp()
    for v in np.random.default_rng(0).normal(size=(20, 3)):
        x = red.full(v)
        assert np.max(np.abs(full.A @ x - full.b)) <= 1e-12 * max(1.0, float(np.max(np.abs(x))))


def test_reduced_objective_and_rows_are_the_full_qps_on_its_feasible_set():
    """At ``x = (v_c, L v_c)`` the reduced objective differs from the full one by a constant, and the reduced
    rows are the full QP's inequality rows (forces, sliding speeds)."""
    _, full, red, _ = _frames_and_qp()
    rng = np.random.default_rng(1)
    diffs = []
    for v in rng.normal(size=(20, 3)):
        x = red.full(v)
        f_full = 0.5 * x @ full.P @ x + full.q @ x
        f_red = 0.5 * v @ red.hess_v @ v + red.grad_v @ v
        diffs.append(f_full - f_red)
        assert np.allclose(red.rows_v @ v - red.h_v, full.G @ x - full.h, rtol=0, atol=1e-12 * (1 + np.abs(x).max()))
        assert np.allclose(red.margin_v @ v, -x[3:], atol=1e-12 * (1 + np.abs(x).max()))
    assert np.ptp(diffs) <= 1e-9 * max(1.0, max(abs(d) for d in diffs))


def test_reduced_budget_rows_are_the_full_budget_rows():
    """The push budget on ``v_c`` is the full QP's ``a_i . (B^-1 G_0 lam^0) <= push`` at ``lam^0 = L_0 v_c``."""
    states, full, red, v_t = _frames_and_qp()
    Gr, hr = tracking._push_budget(states[0].W, reaction_columns(states[0], ("slide+", "slide-"))[0], 0.5)
    for v in np.random.default_rng(2).normal(size=(10, 3)):
        x = red.full(v)
        assert np.allclose(red.budget_v @ v, Gr @ x[:5], atol=1e-12 * (1 + np.abs(x).max()))
    assert np.all(hr == 0.5)


def test_reduction_refuses_a_nearly_singular_pair_and_accepts_a_merely_poor_one():
    """A pair matrix ``N W D`` with ``|det| / |.|_F^2`` below RCOND_MIN falls back to the full QP (None); 100x
    above it the reduction applies."""
    _, _, _, v_t = _frames_and_qp()
    W = np.eye(3)
    tg = np.array([1.0, 1.0])
    z = np.zeros(2)

    def frames(eps: float) -> np.ndarray:
        # n'_1 = n'_0 rotated by eps in the (x, y) plane, v_f = (n_y, -n_x, 0), mu = 0: det(N N') ~ eps^2
        rows = []
        for a in (0.0, eps):
            n = (math.cos(a), math.sin(a), 0.0)
            rows.append((*n, n[1], -n[0], 0.0, 0.0))
        return np.array([rows])

    kw = {"push": 0.5, "force_weight": 0.1, "f_min": z, "s_min": z, "directions": tracking._SPHERE, "solver": None}
    poor = math.sqrt(100 * RCOND_MIN * 2)
    bad = math.sqrt(0.01 * RCOND_MIN * 2)
    assert reduced_margin_qp(frames(poor), W, ("slide+", "slide-"), v_t, tg, **kw) is not None
    assert reduced_margin_qp(frames(bad), W, ("slide+", "slide-"), v_t, tg, **kw) is None


def test_reduction_applies_only_to_two_sliding_contacts_with_a_stacked_backend():
    """Sticking or separating desired modes, or a backend without daqp's stacked form, keep the full QP."""
    states, _, red, v_t = _frames_and_qp()
    frames = np.stack([s.frame_rows for s in states])
    z = np.zeros(2)
    kw = {"push": 0.5, "force_weight": 0.1, "f_min": z, "s_min": z, "directions": tracking._SPHERE}
    tg = np.array([1.0, 1.0])
    assert reduced_margin_qp(frames, states[0].W, ("stick", "slide-"), v_t, tg, solver=None, **kw) is None
    assert reduced_margin_qp(frames, states[0].W, ("slide+", "slide-"), v_t, tg, solver="osqp", **kw) is None
    assert reduced_margin_qp(frames, states[0].W, ("slide+", "slide-"), v_t, tg, solver=None, **kw) is not None


def test_every_scenario_of_the_robust_peg_command_is_decided_by_the_batch_as_predict_decides_it():
    """At the peg-in-hole start the robust command's 33 scenario checks are all decided by the batched verdict
    (no predict call), and predict at each scenario state agrees: unique, the desired modes."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    ctl = Controller(pr)
    c = ctl.command(pr.start)
    state = ctl.state(pr.start)
    b, v = tracking._units(state, pr.command.speed, pr.command.push)
    st = state.with_damping_scaled(1.0 / b)
    su = tracking._setup(st, pr.p2, pr.command.speed / v, pr.command.push / v, pr.command.beta, pr.uncertainty,
                         0.1, 0.2, 0.2, pr.tol, build=False)
    cs = tracking._floats(su)
    v_c = c.v_c / v
    codes = tuple(tracking._CODES[m] for m in su.modes)
    sure = unique_sliding(cs, st.damping, v_c, codes)
    assert sure.shape == (33,) and sure.all()
    for i in range(33):
        pred = predict(tracking._state_at(su, i), v_c)
        assert pred.status == "unique" and tuple(pred.solutions[0].modes) == su.modes


def test_scenario_floats_are_the_perturbed_states_floats():
    """The scenarios' contact floats computed at once equal those of each perturbed ContactState, exactly."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    st = Controller(pr).state(pr.start)
    scen = vertex_scenarios(pr.uncertainty, 2)
    su = tracking._setup(st, pr.p2, 0.5, 0.5, (1.0, 2.0), pr.uncertainty, 0.1, 0.2, 0.2, pr.tol, build=False)
    cs = tracking._floats(su)
    for j, sc in enumerate(scen):
        ps = perturb_state(st, sc)
        for k, g in enumerate(ps.contacts):
            nx, ny = (float(x) for x in g.n)
            rx, ry = (float(x) for x in g.r)
            want = [nx, ny, (nx * ry - ny * rx) / g.rho, ny, -nx, (nx * rx + ny * ry) / g.rho, float(g.mu)]
            assert cs[:, k, j].tolist() == want


def test_phase_two_with_tau_substituted_equals_phase_two_with_tau_free():
    """With ``tau* > 0`` phase 2 with ``tau = 0.98 tau*`` substituted has the optimum of phase 2 with ``tau`` a
    variable (``tau >= 0.98 tau*``), and that ``tau`` sits at its bound."""
    _, _, red, _ = _frames_and_qp()
    z = np.zeros((0, 3))
    x, _, margin = red.solve(z, z[:, 0])
    assert x is not None and margin is not None and margin > 0
    tau = margin / red.lam_ref
    Rv, h, nr, nm = red.rows(z, z[:, 0])
    y, _ = red._phase2_free_tau(Rv, h, nr, nm, tau)
    assert y is not None
    assert np.max(np.abs(y[:3] - x[:3])) <= 1e-6 * np.max(np.abs(x[:3]))
    assert abs(y[3] - 0.98 * tau) <= 1e-6 * tau
