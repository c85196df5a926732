"""The QP synthesizer: closed form as a special case, any SPD damping, robustness, solvers."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from synth import IllPosedError, InfeasibleError, SolverError, load_problem
from synth.certify.scenarios import perturb_state, sample_scenarios
from synth.commands.closed_form import closed_form_command
from synth.commands.synthesize import synthesize
from synth.forward import predict
from synth.geometry.state import contact_state
from synth.model.problem import Uncertainty

from ..strategies import SETTINGS, box_problem, rot, scenarios

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _closed_form_well_posed(pr):
    try:
        cf = closed_form_command(pr)
    except IllPosedError:
        return None
    if "stick" in cf.desired_modes:
        return None  # the closed form pushes along a cone edge: marginal, the QP aims at the cone's centre
    if cf.predicted is not None and cf.predicted.status != "unique":
        return None  # its outcome is not determined (e.g. it can also jam): not well posed
    return cf


def _assert_rel(a, b, rel=1e-6):
    assert np.linalg.norm(np.asarray(a) - np.asarray(b)) <= rel * max(1.0, float(np.linalg.norm(b))), (a, b)


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_qp_reproduces_closed_form_on_problem_files(path):
    """Nominal, B = b I: the QP command equals the closed form (1e-6 relative) on every problem file."""
    pr = load_problem(path)
    if pr.isotropic_damping is None or not 1 <= len(pr.contacts) <= 2:
        pytest.skip("closed form defined for B = b I with one or two contacts")
    cf = _closed_form_well_posed(pr)
    if cf is None:
        pytest.skip("closed form ill-posed or marginal here")
    qp = synthesize(pr, nominal=True)
    _assert_rel(qp.v_c, cf.v_c)


@settings(**SETTINGS)
@given(scenarios(n_contacts=1), st.floats(0.2, 5.0), st.floats(0.1, 3.0))
def test_qp_reproduces_closed_form_one_contact_random(sc, b, push):
    """Random one-contact problems, B = b I: QP == closed form."""
    pr = replace(sc.problem, damping=b * np.eye(3), command=replace(sc.problem.command, push=push))
    cf = _closed_form_well_posed(pr)
    assume(cf is not None)
    _assert_rel(synthesize(pr, nominal=True, predict=False).v_c, cf.v_c)


@pytest.mark.slow
@settings(**SETTINGS)
@given(scenarios(n_contacts=2, mu=0.25), st.floats(0.2, 4.0), st.floats(0.2, 4.0))
def test_qp_reproduces_closed_form_two_contacts_with_beta(sc, b0, b1):
    """Random two-contact problems with beta weights, B = I: QP == closed form."""
    pr = replace(sc.problem, command=replace(sc.problem.command, beta=(b0, b1)))
    cf = _closed_form_well_posed(pr)
    assume(cf is not None)
    try:
        qp = synthesize(pr, nominal=True, predict=False)
    except IllPosedError:
        assume(False)
        raise
    _assert_rel(qp.v_c, cf.v_c)


def _random_spd(rng, cond=20.0):
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    ev = np.exp(rng.uniform(0, math.log(cond), 3))
    return Q @ np.diag(ev) @ Q.T


@pytest.mark.slow
@settings(**SETTINGS)
@given(scenarios(n_contacts=1), st.integers(0, 2**31))
def test_any_spd_damping_moves_forward_model_at_v_t(sc, seed):
    """For a random SPD B the QP's command makes the forward model move at v_o = v_t."""
    B = _random_spd(np.random.default_rng(seed))
    pr = replace(sc.problem, damping=B)
    try:
        cmd = synthesize(pr, nominal=True)
    except IllPosedError:
        assume(False)
        raise
    sols = [s for s in cmd.predicted.solutions if tuple(s.modes) == cmd.desired_modes]
    assert sols, cmd.predicted
    assert np.allclose(sols[0].v_o, cmd.v_t, atol=1e-9 * max(1.0, float(np.linalg.norm(cmd.v_c))))


def _corner(mu, goal_dx=0.8, phi=0.3, B=None, unc=None, push=0.5):
    v0 = rot(phi) @ np.array([-0.5, -0.25])
    start = (float(-v0[0]), float(-v0[1]), phi)
    pr = box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}], start,
                     (start[0] + goal_dx, start[1], phi), mu=mu)
    pr = replace(pr, command=replace(pr.command, push=push), uncertainty=unc)
    return pr if B is None else replace(pr, damping=B)


def test_closed_form_misses_v_t_on_anisotropic_damping():
    """On an anisotropic B the closed form's motion is off v_t by more than 10 %; the QP's is exact."""
    B = np.diag([1.0, 6.0, 0.3])
    pr = _corner(0.3, B=B)
    cf = closed_form_command(pr)
    qp = synthesize(pr, nominal=True)
    v_cf = [s.v_o for s in cf.predicted.solutions]
    assert all(np.linalg.norm(np.asarray(v) - cf.v_t) > 0.1 * np.linalg.norm(cf.v_t) for v in v_cf)
    (s,) = [s for s in qp.predicted.solutions if tuple(s.modes) == qp.desired_modes]
    assert np.allclose(s.v_o, qp.v_t, atol=1e-10)


def _keeps_modes(state, v_c, modes):
    return any(tuple(s.modes) == tuple(modes) for s in predict(state, v_c).solutions)


def test_robust_command_keeps_modes_where_closed_form_loses_them():
    """Slow sliding under a firm push: with mu in [0.2, 0.6] the closed form sticks at high mu, the robust
    QP slides at every sampled scenario."""
    unc = Uncertainty(mu=(0.2, 0.6), normal_angle=0.02, position=0.005)
    pr = _corner(0.3, unc=unc, push=1.0)
    pr = replace(pr, command=replace(pr.command, speed=0.1))
    state = contact_state(pr)
    cf = closed_form_command(pr)
    qp = synthesize(pr)
    rng = np.random.default_rng(1)
    scen = sample_scenarios(unc, 1, 300, rng)
    lost_cf = sum(not _keeps_modes(perturb_state(state, sc), cf.v_c, cf.desired_modes) for sc in scen)
    lost_qp = sum(not _keeps_modes(perturb_state(state, sc), qp.v_c, qp.desired_modes) for sc in scen)
    assert lost_qp == 0
    assert lost_cf > 50


def test_robust_command_holds_normal_force_margin_at_samples():
    """Robust QP commands keep at least the minimum normal force at sampled scenarios."""
    unc = Uncertainty(mu=(0.25, 0.35), normal_angle=0.03, position=0.01)
    pr = _corner(0.3, unc=unc)
    qp = synthesize(pr)
    f_min = qp.details["f_min"][0]
    state = contact_state(pr)
    rng = np.random.default_rng(2)
    for sc in sample_scenarios(unc, 1, 100, rng):
        sols = [s for s in predict(perturb_state(state, sc), qp.v_c).solutions if tuple(s.modes) == qp.desired_modes]
        assert sols and sols[0].lam_n[0] >= 0.5 * f_min


def test_unmeetable_uncertainty_reports_largest_that_can():
    """An uncertainty set that cannot be met raises InfeasibleError with the largest feasible fraction."""
    unc = Uncertainty(mu=(0.0, 3.0), normal_angle=1.2, position=0.0)
    pr = _corner(0.3, unc=unc)
    with pytest.raises(InfeasibleError, match="largest set that can be met") as info:
        synthesize(pr)
    largest = info.value.largest
    assert largest is not None and 0 < largest["fraction"] < 1
    ok = replace(pr, uncertainty=unc.scaled(0.95 * largest["fraction"], 0.3))
    synthesize(ok, predict=False)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_every_backend_gives_the_same_command(solver):
    """Every installed backend gives the same command (1e-6) and reports status and residuals."""
    pr = _corner(0.4)
    ref = synthesize(pr, nominal=True, predict=False)
    cmd = synthesize(pr, nominal=True, solver=solver, predict=False)
    _assert_rel(cmd.v_c, ref.v_c)
    assert cmd.solver is not None and cmd.solver.name == solver and cmd.solver.status == "optimal"
    assert cmd.solver.primal_residual <= 1e-6


def test_unknown_solver_is_a_clear_error():
    """An unknown backend name raises SolverError listing the installed backends."""
    with pytest.raises(SolverError, match="installed QP backends: .*daqp"):
        synthesize(_corner(0.3), solver="nope")


def test_wedging_peg_file_closed_form_ambiguous_qp_unique():
    """problems/peg-in-hole-wedging-mu1: the closed form can jam beside sliding; the margin QP's outcome is unique,
    and the default QP switches to it by itself."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-wedging-mu1.toml")
    cf = closed_form_command(pr)
    assert cf.predicted.status == "ambiguous"
    assert any(all(m == "stick" for m in s.modes) for s in cf.predicted.solutions)
    plain = synthesize(pr, maximize_margin=False)
    assert np.allclose(plain.v_c, cf.v_c, atol=1e-9) and plain.predicted.status == "ambiguous"
    auto = synthesize(pr)
    assert auto.predicted.status == "unique" and "auto_margin" in auto.details
    qp = synthesize(pr, maximize_margin=True)
    assert qp.predicted.status == "unique" and tuple(qp.predicted.solutions[0].modes) == qp.desired_modes
    assert np.allclose(qp.predicted.solutions[0].v_o, qp.v_t, rtol=0.05, atol=0.05 * np.linalg.norm(qp.v_t))


def test_wedging_under_uncertainty_says_why_it_cannot_be_unique():
    """With mu up to 1.1 the wedge cannot be avoided: the error names the wedging condition."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-wedging-mu1.toml")
    pr = replace(pr, uncertainty=Uncertainty(mu=(0.9, 1.1), normal_angle=0.005, position=0.001))
    with pytest.raises(InfeasibleError, match="wedging") as info:
        synthesize(pr)
    assert info.value.command is not None


def test_uncertain_corner_file_closed_form_loses_mode_qp_keeps_it():
    """problems/corner-slow-slide-uncertain: sampled scenarios lose the closed form's mode, never the robust QP's."""
    pr = load_problem(ROOT / "problems" / "corner-slow-slide-uncertain.toml")
    state = contact_state(pr)
    cf, qp = closed_form_command(pr), synthesize(pr)
    scen = sample_scenarios(pr.uncertainty, 1, 200, np.random.default_rng(7))
    lost_cf = sum(not _keeps_modes(perturb_state(state, sc), cf.v_c, cf.desired_modes) for sc in scen)
    lost_qp = sum(not _keeps_modes(perturb_state(state, sc), qp.v_c, qp.desired_modes) for sc in scen)
    assert lost_qp == 0 < lost_cf


def test_two_contact_robust_margin_command_unique_at_every_vertex_scenario():
    """problems/peg-in-hole-two-contacts (uncertain, two contacts): the outcome is unique at every scenario."""
    from synth.certify.scenarios import vertex_scenarios

    pr = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    qp = synthesize(pr)
    assert qp.details["ambiguous_scenarios"] == 0
    state = contact_state(pr)
    for sc in vertex_scenarios(pr.uncertainty, 2) + sample_scenarios(pr.uncertainty, 2, 50, np.random.default_rng(3)):
        pred = predict(perturb_state(state, sc), qp.v_c)
        assert pred.status == "unique" and tuple(pred.solutions[0].modes) == qp.desired_modes
