"""Every margin synth reports is a guarantee: scanned point by point, the outcome is unique and desired."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from synth import load_problem
from synth.certify.margins import guaranteed, margins_from_state, uncertainty_box
from synth.certify.scenarios import Scenario, perturb_state
from synth.commands.closed_form import closed_form_command
from synth.commands.synthesize import synthesize
from synth.errors import SynthError
from synth.forward import predict
from synth.geometry.state import contact_state

from ..strategies import SETTINGS, scenarios

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))


def _with_mu(state, mu):
    return replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts))


def _commands(pr):
    out = {}
    for name, make in (("closed-form", lambda: closed_form_command(pr)), ("qp", lambda: synthesize(pr))):
        try:
            out[name] = make()
        except SynthError:
            pass
    return out


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_every_margin_is_guaranteed_at_200_scanned_points(path):
    """Inside every reported margin (mu interval, normal-angle and position boxes, certified scale) the forward
    model's outcome is unique and in the desired modes, at 200 scanned points each."""
    pr = load_problem(path)
    st = contact_state(pr)
    rng = np.random.default_rng(7)
    K = len(st.contacts)
    for name, cmd in _commands(pr).items():
        m = margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size, uncertainty=pr.uncertainty)
        ok = guaranteed(predict(st, cmd.v_c), cmd.desired_modes)
        assert m.holds == ok, (name, "holds must mean unique and desired")
        if not m.holds:
            assert math.isnan(m.mu_interval[0]) and m.certified_scale == 0.0
            continue
        lo, hi = m.mu_interval
        for mu in np.linspace(lo, hi, 200):
            assert guaranteed(predict(_with_mu(st, mu), cmd.v_c), cmd.desired_modes), (name, "mu", mu)
        zeros = (0.0,) * K
        for which, r in (("normal_angle", m.normal_angle), ("position", m.position)):
            pts = np.vstack([r * rng.uniform(-1, 1, (196, K)), r * np.array([[1.0] * K, [-1.0] * K,
                                                                              [1.0, -1.0][:K], [-1.0, 1.0][:K]])])
            for x in pts:
                sc = Scenario(None, tuple(x), zeros) if which == "normal_angle" else Scenario(None, zeros, tuple(x))
                assert guaranteed(predict(perturb_state(st, sc), cmd.v_c), cmd.desired_modes), (name, which, x)
        box, _ = uncertainty_box(pr.uncertainty, float(st.contacts[0].mu), K, pr.size)
        s = m.certified_scale
        for u in rng.uniform(-1, 1, (200, box.dims)):
            sc = box.scenario(s, u)
            assert guaranteed(predict(perturb_state(st, sc), cmd.v_c), cmd.desired_modes), (name, "scale", s, sc)


def test_margins_report_uniqueness_not_existence_on_the_wedging_peg():
    """On the wedging peg the closed form's desired sliding exists beside a jam: it does not hold, and its
    existence interval is reported apart (issue 10, finding 1)."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-wedging-mu1.toml")
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    m = margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size)
    assert predict(st, cmd.v_c).status == "ambiguous"
    assert m.exists and not m.holds
    assert m.mu_interval_exists[0] <= pr.mu <= m.mu_interval_exists[1]
    assert math.isnan(m.mu_interval[0]) and m.certified_scale == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["peg-in-hole-wedging-mu1", "peg-in-hole-two-contacts"])
def test_mu_interval_ends_where_the_outcome_stops_being_unique(name):
    """The reported mu interval stops where ambiguity starts: just beyond its upper end the outcome is not
    guaranteed (the old margins reported the much wider existence interval)."""
    pr = load_problem(ROOT / "problems" / f"{name}.toml")
    st = contact_state(pr)
    cmd = synthesize(pr)
    m = margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size)
    assert m.holds
    lo, hi = m.mu_interval
    assert hi < m.mu_interval_exists[1]
    beyond = hi + 1e-6 * max(1.0, hi)
    assert not guaranteed(predict(_with_mu(st, beyond), cmd.v_c), cmd.desired_modes)
    assert guaranteed(predict(_with_mu(st, hi), cmd.v_c), cmd.desired_modes)


def test_two_contacts_with_anisotropic_b_are_not_refused_when_a_unique_command_exists():
    """Issue 10, finding 3: one contact alone is not pressed by its cone edge (n'^T B^-1 d < 0), yet the pair is:
    v_c = v_t - B^-1 (d_1 + d_2) / 2 is unique and desired, and the QP finds a unique desired command too."""
    pr = load_problem(ROOT / "tests" / "data" / "two-type-a-anisotropic.toml")
    st = contact_state(pr)
    cmd = synthesize(pr)
    assert cmd.desired_modes == ("slide-", "slide-")
    W = np.linalg.inv(pr.damping)
    ds = [g.n_prime + g.mu * g.v_f for g in st.contacts]  # slide-: reaction along n' + mu v_f
    assert min(float(g.n_prime @ W @ d) for g, d in zip(st.contacts, ds, strict=True)) < 0
    by_hand = cmd.v_t - W @ (0.5 * ds[0] + 0.5 * ds[1])
    assert guaranteed(predict(st, by_hand), cmd.desired_modes)
    assert guaranteed(predict(st, cmd.v_c), cmd.desired_modes)


def test_two_contacts_whose_qp_command_could_separate_one_get_a_unique_force_split():
    """Found by CI: the two-contact QP's command could also separate or stick one contact, and the margin QP's jam
    cuts cannot exclude that; a split v_c = v_t - B^-1 (l_1 d_1 + l_2 d_2) with a unique outcome exists (the
    forward model confirms it), and synthesize returns one, with v_o = v_t."""
    pr = load_problem(ROOT / "tests" / "data" / "two-type-a-separating-alternative.toml")
    st = contact_state(pr)
    cmd = synthesize(pr)
    assert cmd.desired_modes == ("slide-", "slide-")
    pred = predict(st, cmd.v_c)
    assert guaranteed(pred, cmd.desired_modes), [s.modes for s in pred.solutions]
    np.testing.assert_allclose(pred.solutions[0].v_o, cmd.v_t, atol=1e-9)


def _spd(draw):
    L = np.array([[draw(st_floats(0.3, 2.0)), 0, 0], [draw(st_floats(-1, 1)), draw(st_floats(0.3, 2.0)), 0],
                  [draw(st_floats(-1, 1)), draw(st_floats(-1, 1)), draw(st_floats(0.3, 2.0))]])
    return L @ L.T


st_floats = hst.floats


@hst.composite
def _two_contacts_any_b(draw):
    sc = draw(scenarios(n_contacts=2))
    return replace(sc.problem, damping=_spd(draw))


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 60})
@given(pr=_two_contacts_any_b())
def test_no_false_refusal_with_two_sliding_contacts(pr):
    """Whenever a grid over the force split v_c = v_t - B^-1 (l_1 d_1 + l_2 d_2) finds a unique outcome in the
    desired (sliding) modes, the QP does not refuse, and its own command is unique and desired too."""
    from synth.geometry.desired import SLIDING_SENSE, desired_modes, desired_velocity

    st_ = contact_state(pr)
    try:
        v_t = desired_velocity(st_.contacts, pr.p1, pr.p2, pr.command.speed, tol=pr.tol)
    except SynthError:
        return
    modes = desired_modes(st_.contacts, v_t)
    if any(SLIDING_SENSE[m] == 0 for m in modes):
        return
    W = np.linalg.inv(pr.damping)
    ds = [g.n_prime - SLIDING_SENSE[m] * g.mu * g.v_f for g, m in zip(st_.contacts, modes, strict=True)]
    found = None
    for a in np.linspace(0.02, np.pi / 2 - 0.02, 12):
        for mag in (0.25, 1.0, 4.0):
            v_c = v_t - W @ (mag * (np.cos(a) * ds[0] + np.sin(a) * ds[1]))
            if guaranteed(predict(st_, v_c), modes):
                found = v_c
                break
        if found is not None:
            break
    if found is None:
        return
    cmd = synthesize(pr)  # must not raise
    assert cmd.desired_modes == modes
    assert guaranteed(predict(st_, cmd.v_c), modes), [s.modes for s in predict(st_, cmd.v_c).solutions]
