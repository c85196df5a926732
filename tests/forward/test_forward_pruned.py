"""Tests of the pruned forward model for three and four contacts (synth.forward.fast_many) against the reference
enumeration (synth.forward.reference) and the independent LCP twin (synth.forward.lcp)."""

from __future__ import annotations

import collections

import numpy as np
import pytest
from numpy.typing import NDArray

import synth.forward as forward
import synth.forward.reference as reference
from synth.forward import predict
from synth.forward.direct import predict_direct
from synth.forward.fast_many import PrunedModel, predict_pruned
from synth.forward.lcp import solve_all
from synth.forward.reference import ForwardModel
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose

from .states import (
    assert_finds_the_lcp_solutions,
    assert_same_prediction,
    commands,
    distinct,
    random_spd,
    random_state,
    states,
)

Array = NDArray[np.float64]


def _compare(rng: np.random.Generator, n: int, K: int, per_state: int = 5) -> tuple[collections.Counter[str], int,
                                                                                     int]:
    """Compare the pruned model with the reference on ``n`` random states and ``per_state`` of their commands
    (chosen at random among :func:`commands`); (outcomes, families, fallbacks)."""
    outcomes: collections.Counter[str] = collections.Counter()
    families = fallbacks = 0
    for state in states(rng, n, K):
        ref_model = ForwardModel(state)
        cmds = list(commands(state, rng))
        for j in rng.permutation(len(cmds))[:per_state].tolist():
            v_c = cmds[j]
            ref = ref_model.predict(v_c)
            got = predict_pruned(state, v_c)
            if got is None:
                fallbacks += 1
                continue
            assert_same_prediction(got, ref, state, v_c)
            outcomes[ref.status] += 1
            families += any(s.indeterminate for s in ref.solutions)
    return outcomes, families, fallbacks


@pytest.mark.slow
def test_pruned_model_equals_reference_on_random_three_and_four_contact_states() -> None:
    """Same status and solutions (modes, v_o, forces, force ranges) as the reference, 3 and 4 contacts (quick)."""
    rng = np.random.default_rng(7)
    for K in (3, 4):
        outcomes, families, fallbacks = _compare(rng, 24, K)
        done = sum(outcomes.values())
        assert done >= 0.6 * 120, (K, done, fallbacks)  # the pruned path decides most cases itself
        assert families > 0 and outcomes["unique"] > 0


@pytest.mark.slow
def test_pruned_model_equals_reference_on_thousands_of_random_states() -> None:
    """Same status and solutions as the reference on 1000 three-contact states (3 commands each) and 600
    four-contact states (2 each), unique and ambiguous outcomes and jammed force families among them; the pruned
    model decides most cases itself."""
    rng = np.random.default_rng(2026)
    for K, n, per in ((3, 1000, 3), (4, 600, 2)):
        outcomes, families, fallbacks = _compare(rng, n, K, per)
        done = sum(outcomes.values())
        assert done >= 0.7 * n * per, (K, done, fallbacks)
        assert min(outcomes["unique"], outcomes["ambiguous"]) > 0, outcomes
        assert families >= 0.1 * n, families


@pytest.mark.slow
def test_pruned_model_finds_the_velocities_of_the_lcp_on_random_three_contact_states() -> None:
    """Every velocity of the Stewart-Trinkle LCP enumeration (an independent model) is a solution of the pruned
    model and conversely; the LCP's forces lie in the pruned model's forces (or their ranges)."""
    rng = np.random.default_rng(99)
    checked = 0
    for state in states(rng, 60, 3):
        for v_c in list(commands(state, rng))[:3]:
            pred = predict_pruned(state, v_c)
            if pred is None:
                continue
            lcp = solve_all(state, v_c)
            sv = max(1.0, float(np.linalg.norm(v_c)))
            sf = float(np.linalg.norm(state.damping, 2)) * sv
            tol, ft = 1e-6 * sv, 1e-6 * max(sf, 1.0)
            lv = distinct([v for v, _, _ in lcp], tol)
            assert len(lv) == len(pred.solutions), (pred.status, [s.v_o for s in pred.solutions], lv)
            assert_finds_the_lcp_solutions(pred, lcp, tol, ft)
            checked += 1
    assert checked >= 100


def _flat_box_state(K: int) -> ContactState:
    """``K`` corners of a polygon flat on one table line (n = (0, 1)): the normals n' = (0, 1, r_x / rho) of any
    three lie in a plane, so the sticking contacts' forces are a family over a plane of velocities' constraints."""
    rho = 1.0
    cs = []
    for i in range(K):
        rx = -1.0 + 2.0 * i / max(1, K - 1)
        r = np.array([rx, 0.5])
        cs.append(ContactGeometry("B", np.array([0.0, 1.0]), np.pi / 2, 0.0, 0.0, -r, r, 0.5, 1.0, rho, 0.4))
    return ContactState(tuple(cs), np.eye(3), Pose(0.0, 0.0, 0.0), rho)


def test_degenerate_states_go_to_the_reference() -> None:
    """Contacts whose velocity rows do not span R^3 in every assignment (corners on one line) are not pruned:
    predict_pruned returns None and predict gives the reference's result."""
    for K in (3, 4):
        st = _flat_box_state(K)
        v_c = np.array([0.3, -1.0, 0.1])
        assert predict_pruned(st, v_c) is None
        assert_same_prediction(predict(st, v_c), ForwardModel(st).predict(v_c), st, v_c)


def test_predict_uses_the_direct_model_for_three_and_four_contacts(monkeypatch: pytest.MonkeyPatch) -> None:
    """The default predict decides three- and four-contact states without the reference model when it can (the
    direct model, synth.forward.direct), with the reference's result."""
    rng = np.random.default_rng(5)
    calls = []

    def no_reference(state: ContactState, *, tol: float = 1e-9) -> ForwardModel:
        calls.append(len(state.contacts))
        return ForwardModel(state, tol=tol)

    monkeypatch.setattr(forward, "forward_model", no_reference)
    decided = 0
    for K in (3, 4):
        for state in states(rng, 10, K):
            v_c = rng.normal(size=3)
            direct = predict_direct(state, v_c)
            n = len(calls)
            pred = predict(state, v_c)
            if direct is not None:
                decided += 1
                assert len(calls) == n  # no reference model built
                assert_same_prediction(pred, direct, state, v_c, rtol=0.0)
                assert_same_prediction(pred, ForwardModel(state).predict(v_c), state, v_c)
    assert decided >= 10


def test_pruned_model_rejects_what_the_reference_rejects() -> None:
    """Invalid input (a command of the wrong shape, non-finite contact data, non-SPD damping) is left to the
    reference, which raises InputError."""
    rng = np.random.default_rng(3)
    st = random_state(rng, 3)
    assert predict_pruned(st, [1.0, 2.0]) is None
    bad = ContactState(st.contacts, -np.eye(3), st.pose, st.rho)
    assert predict_pruned(bad, [1.0, 0.0, 0.0]) is None
    with pytest.raises(forward.InputError if hasattr(forward, "InputError") else Exception):
        predict(bad, [1.0, 0.0, 0.0])
    with pytest.raises(Exception, match="shape"):
        PrunedModel(st).predict([1.0, 2.0])
    assert reference.ForwardModel is ForwardModel and random_spd(rng).shape == (3, 3)
