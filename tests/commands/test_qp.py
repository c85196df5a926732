"""The QP as data: the nominal builder's coordinates, the direct daqp call and the KKT check."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from synth import IllPosedError, SolverError
from synth.commands.qp.backends import solve_qp
from synth.commands.qp.build import build_command_qp, force_targets
from synth.commands.qp.kkt import kkt_residuals
from synth.commands.qp.nominal import build_nominal_qp
from synth.geometry.desired import desired_modes, desired_velocity
from synth.geometry.state import contact_state

from ..strategies import SETTINGS, scenarios


def _random_spd(rng: np.random.Generator) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q @ np.diag(rng.uniform(0.3, 3.0, 3)) @ Q.T


def _random_start(sc, seed):  # noqa: ANN001, ANN202
    """The scenario's problem with a random SPD damping: ``(rng, problem, start state, v_t)``; draws whose
    desired motion is ill-posed are skipped."""
    rng = np.random.default_rng(seed)
    pr = replace(sc.problem, damping=_random_spd(rng))
    state = contact_state(pr)
    try:
        v_t = desired_velocity(state.contacts, pr.p1, pr.p2, 1.0)
    except IllPosedError:
        assume(False)
    return rng, pr, state, v_t


def _qps(sc, seed, stick=False):  # noqa: ANN001, ANN202
    rng, pr, state, v_t = _random_start(sc, seed)
    modes = ("stick",) * len(state.contacts) if stick else desired_modes(state.contacts, v_t)
    tg = force_targets(state, modes, 0.7, (1.0, 0.6)[:len(modes)] if len(modes) == 2 else (1.0,))
    general = build_command_qp([state], modes, v_t, tg, push=0.7)
    try:
        nominal = build_nominal_qp(state, modes, v_t, tg, push=0.7)
    except IllPosedError:  # a sliding reaction that does not press its contact (checked by this builder only)
        assume(False)
    return general, nominal, rng


def _transform(nominal) -> np.ndarray:  # noqa: ANN001
    """``x = T y``: the general QP's variables from the nominal one's (v_c from the command map)."""
    n = nominal.n
    T = np.eye(n)
    T[:3] = nominal.command_map
    return T


@settings(**{**SETTINGS, "max_examples": 40})
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2), st.booleans(), st.integers(0, 2**31))
def test_nominal_qp_is_the_general_qp_in_other_coordinates(sc, stick, seed):
    """For random y: the nominal objective at y equals the general one at x = T y, and both QPs' constraint
    residuals are the same multiset, so the two QPs are one problem (on random SPD B, sliding or sticking)."""
    general, nominal, rng = _qps(sc, seed, stick)
    T = _transform(nominal)
    assert general.n == nominal.n
    for _ in range(5):
        y = rng.normal(size=nominal.n)
        x = T @ y
        f_nom = 0.5 * y @ nominal.P @ y + nominal.q @ y
        f_gen = 0.5 * x @ general.P @ x + general.q @ x
        assert abs(f_nom - f_gen) <= 1e-9 * max(1.0, abs(f_gen))
        for a, b in (((general.G @ x - general.h), (nominal.G @ y - nominal.h)),
                     ((general.A @ x - general.b), (nominal.A @ y - nominal.b))):
            assert np.allclose(np.sort(a), np.sort(b), atol=1e-9)
        # the predicted motion v_o is y[:3] in the nominal coordinates
        assert np.allclose(general.velocity_maps[0] @ x, nominal.velocity_maps[0] @ y, atol=1e-9)


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 40})
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2), st.integers(0, 2**31))
def test_nominal_and_general_qp_have_the_same_optimum(sc, seed):
    """Solved by daqp, both give the same command and forces to 1e-9 (or are both infeasible)."""
    general, nominal, _ = _qps(sc, seed)
    xg, _ = solve_qp(general)
    yn, _ = solve_qp(nominal)
    assert (xg is None) == (yn is None)
    if xg is None:
        return
    x = _transform(nominal) @ yn
    assert np.allclose(x, xg, atol=1e-9 * max(1.0, float(abs(xg).max())))
    assert np.allclose(nominal.command(yn), xg[:3], atol=1e-9 * max(1.0, float(abs(xg).max())))


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 15})
@given(scenarios(n_contacts=2), st.integers(0, 2**31))
def test_direct_daqp_agrees_with_osqp_through_qpsolvers(sc, seed):
    """The direct daqp call and OSQP (through qpsolvers) reach the same optimal value and command on a
    4-scenario QP (forces of near-degenerate contacts may differ within OSQP's accuracy)."""
    from synth.certify.scenarios import Scenario, perturb_state

    rng, pr, s0, v_t = _random_start(sc, seed)
    states = [s0] + [perturb_state(s0, Scenario(float(rng.uniform(0.1, 0.5)), (0.01, -0.01), (0.001, 0.0)))
                     for _ in range(3)]
    modes = desired_modes(s0.contacts, v_t)
    qp = build_command_qp(states, modes, v_t, force_targets(s0, modes, 0.5, (1.0, 1.0)), push=0.5)
    xd, info_d = solve_qp(qp)
    xo, info_o = solve_qp(qp, "osqp")
    assert (xd is None) == (xo is None)
    if xd is not None:
        assert info_d.status == info_o.status == "optimal"
        fd = 0.5 * xd @ qp.P @ xd + qp.q @ xd
        fo = 0.5 * xo @ qp.P @ xo + qp.q @ xo
        # exact on most draws (1e-15); near-degenerate ones carry large multipliers, where a 1e-9 primal
        # residual moves the optimal value by up to ~1e-5
        assert abs(fd - fo) <= 1e-4 * max(1.0, abs(fd))
        assert np.allclose(xd[:3], xo[:3], atol=1e-4 * max(1.0, float(abs(xd).max())))


def test_daqp_leaves_its_inputs_unchanged():
    """The direct call shares bound and sense arrays between QPs of one shape: daqp must not write them."""
    from synth import load_problem

    pr = load_problem("problems/peg-at-chamfer.toml")
    state = contact_state(pr)
    v_t = desired_velocity(state.contacts, pr.p1, pr.p2, 1.0)
    modes = desired_modes(state.contacts, v_t)
    qp = build_nominal_qp(state, modes, v_t, force_targets(state, modes, 0.5, (1.0,)), push=0.5)
    before = [a.copy() for a in (qp.P, qp.q, *qp.stacked)]
    x, _ = solve_qp(qp)
    assert x is not None
    assert all(np.array_equal(a, b) for a, b in zip(before, (qp.P, qp.q, *qp.stacked), strict=True))


def _small_qp():  # noqa: ANN202
    from synth.commands.qp.build import CommandQP

    # min 1/2 |x|^2 - x0  s.t.  x1 >= 1,  x0 + x1 + x2 = 3
    P = np.eye(3)
    q = np.array([-1.0, 0.0, 0.0])
    G = np.array([[0.0, -1.0, 0.0]])
    h = np.array([-1.0])
    A = np.array([[1.0, 1.0, 1.0]])
    b = np.array([3.0])
    return CommandQP(P, q, G, h, A, b, [], [np.eye(3)], np.zeros(0))


def test_solve_qp_matches_a_hand_solved_qp():
    """The QP min 1/2|x|^2 - x0 s.t. x1 >= 1, sum x = 3, solved by hand.

    Without the inequality, stationarity gives x = (5/3, 2/3, 2/3), which has x1 < 1; so x1 = 1 is
    active, and minimizing 1/2(x0^2 + x2^2) - x0 over x0 + x2 = 2 gives x0 = 1.5, x2 = 0.5.
    """
    x, info = solve_qp(_small_qp())
    assert x is not None and np.allclose(x, [1.5, 1.0, 0.5], atol=1e-12)
    assert info.primal_residual <= 1e-12 and info.dual_residual <= 1e-12 and abs(info.duality_gap) <= 1e-12


def test_kkt_residuals_detect_a_wrong_point():
    """Moving x off the optimum or flipping a multiplier shows in the residuals (the check can fail)."""
    qp = _small_qp()
    x, _ = solve_qp(qp)
    import daqp

    C, bu, bl, sense = qp.stacked
    _, _, _, out = daqp.solve(qp.P, qp.q, C, bu, bl, sense)
    lam = out["lam"]
    assert max(kkt_residuals(qp, x, lam)[:2]) <= 1e-12
    assert kkt_residuals(qp, x + np.array([0.0, -0.1, 0.0]), lam)[0] >= 0.1 - 1e-12  # x1 >= 1 violated
    assert kkt_residuals(qp, x, -lam)[1] >= 0.1  # stationarity broken


def test_daqp_failure_is_a_solver_error_not_an_infeasible_answer():
    """A nonconvex objective makes daqp fail with its own flag: reported as SolverError, not as infeasible."""
    qp = replace(_small_qp(), P=-np.eye(3))
    with pytest.raises(SolverError, match="exit flag -[0-9]+: "):
        solve_qp(qp)


def test_infeasible_qp_returns_none():
    """Contradictory constraints: x is None and the status says infeasible, for daqp and for OSQP."""
    qp = _small_qp()
    qp = replace(qp, G=np.vstack([qp.G, [[0.0, 1.0, 0.0]]]), h=np.array([-1.0, 0.5]))  # x1 >= 1 and x1 <= 0.5
    for solver in ("daqp", "osqp"):
        x, info = solve_qp(qp, solver)
        assert x is None and info.status == "infeasible"


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 40})
@given(scenarios(n_contacts=1) | scenarios(n_contacts=2), st.integers(0, 2**31), st.integers(1, 4),
       st.sampled_from(["desired", "stick", "mixed"]))
def test_command_qp_encodes_the_predicted_motion_and_forces(sc, seed, S, which):
    """For random x = (v_c, lam^1..lam^S): the QP's objective equals sum_s w_s (|v_o^s - v_t|^2 +
    sum_j c_j (lam^s_j - lam*_j)^2) up to its constant, with v_o^s = v_c + B^-1 G^s lam^s from the reaction
    columns, and its constraint rows are exactly n'.v_o (= 0), v_f.v_o (= 0, sticking), lam_n >= f_min,
    sigma v_f.v_o >= s_min and |lam_t| <= mu lam_n, in every scenario."""
    from synth.certify.scenarios import Scenario, perturb_state
    from synth.commands.qp.build import reaction_columns

    rng, pr, s0, v_t = _random_start(sc, seed)
    K = len(s0.contacts)
    modes = {"desired": desired_modes(s0.contacts, v_t), "stick": ("stick",) * K,
             "mixed": ("stick", "slide-")[:K]}[which]
    states = [s0] + [perturb_state(s0, Scenario(float(rng.uniform(0.0, 1.0)), tuple(rng.uniform(-0.02, 0.02, K)),
                                                tuple(rng.uniform(-0.01, 0.01, K)))) for _ in range(S - 1)]
    tg = force_targets(s0, modes, 0.7, (1.0, 0.6) if K == 2 else (1.0,))
    f_min = rng.uniform(0, 0.3, K)
    s_min = rng.uniform(0, 0.3, K)
    w = rng.uniform(0.5, 2.0, S)
    qp = build_command_qp(states, modes, v_t, tg, push=0.7, force_weight=0.3, f_min=f_min, s_min=s_min, weights=w)
    W = np.linalg.inv(pr.damping)
    m = len(tg)
    assert qp.n == 3 + S * m
    tmax = float(abs(tg).max())
    c = 0.3 * 0.7**2 / np.where(tg != 0, tg, tmax) ** 2
    for _ in range(3):
        x = rng.normal(size=qp.n)
        v_c = x[:3]
        obj, eq, ineq = 0.0, [], []
        for s, st_ in enumerate(states):
            lam = x[3 + s * m: 3 + (s + 1) * m]
            G, meta = reaction_columns(st_, modes)
            v_o = v_c + W @ G @ lam
            assert np.allclose(qp.velocity_maps[s] @ x, v_o, atol=1e-12)
            obj += w[s] * (float((v_o - v_t) @ (v_o - v_t)) + float(c @ (lam - tg) ** 2))
            j = 0
            for k, mo in enumerate(modes):
                g = st_.contacts[k]
                eq.append(g.n_prime @ v_o)
                ineq.append(f_min[k] - lam[j])
                if mo == "stick":
                    eq.append(g.v_f @ v_o)
                    ineq += [lam[j + 1] - g.mu * lam[j], -lam[j + 1] - g.mu * lam[j]]
                    j += 2
                else:
                    ineq.append(s_min[k] - (1 if mo == "slide+" else -1) * (g.v_f @ v_o))
                    j += 1
        const = sum(w[s] * (float(v_t @ v_t) + float(c @ tg**2)) for s in range(S))
        assert abs(0.5 * x @ qp.P @ x + qp.q @ x + const - obj) <= 1e-9 * max(1.0, obj)
        assert np.allclose(np.sort(qp.A @ x - qp.b), np.sort(eq), atol=1e-10)
        assert np.allclose(np.sort(qp.G @ x - qp.h), np.sort(ineq), atol=1e-10)
