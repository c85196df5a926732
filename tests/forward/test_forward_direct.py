"""Tests of the direct forward model for three and four contacts (synth.forward.direct) against the reference
enumeration (synth.forward.reference) and the independent LCP twin (synth.forward.lcp), on random and on degenerate
states (parallel and antiparallel normals, coincident contact points, mu = 0, zero lever arms)."""

from __future__ import annotations

import collections
import math
from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import NDArray

import synth.forward as forward
from synth.forward import predict
from synth.forward.direct import DirectModel, _damping_doubt, _det3, _inv3, _inv3_batched, predict_direct
from synth.forward.lcp import solve_all
from synth.forward.pruning import _Doubt
from synth.forward.reference import ForwardModel
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.damping import damping_defect
from synth.model.problem import Pose

from .states import (
    assert_finds_the_lcp_solutions,
    assert_same_prediction,
    channel_state,
    commands,
    degenerate_state,
    distinct,
    random_spd,
    states,
)

Array = NDArray[np.float64]


def _compare(rng: np.random.Generator, n: int, K: int, per_state: int,
             make: Callable[[np.random.Generator, int], ContactState] | None = None) -> tuple[
        collections.Counter[str], int, int]:
    """Compare :func:`predict_direct` and :func:`predict` with the reference on ``n`` states and ``per_state`` of
    their commands; (outcomes of the cases the direct model decided, of them with a force family, fallbacks)."""
    outcomes: collections.Counter[str] = collections.Counter()
    families = fallbacks = 0
    gen = (make(rng, K) for _ in range(n)) if make is not None else states(rng, n, K)
    for state in gen:
        ref_model = ForwardModel(state)
        cmds = list(commands(state, rng))
        for j in rng.permutation(len(cmds))[:per_state].tolist():
            v_c = cmds[j]
            ref = ref_model.predict(v_c)
            assert_same_prediction(predict(state, v_c), ref, state, v_c)
            got = predict_direct(state, v_c)
            if got is None:
                fallbacks += 1
                continue
            assert_same_prediction(got, ref, state, v_c)
            outcomes[ref.status] += 1
            families += any(s.indeterminate for s in ref.solutions)
    return outcomes, families, fallbacks


def test_direct_model_equals_reference_on_random_three_and_four_contact_states() -> None:
    """Same status and solutions (modes, v_o, forces, force ranges) as the reference on random 3- and 4-contact
    states (quick): the direct model decides most of them itself."""
    rng = np.random.default_rng(11)
    for K in (3, 4):
        outcomes, families, fallbacks = _compare(rng, 12, K, 3)
        assert sum(outcomes.values()) >= 0.6 * 36, (K, outcomes, fallbacks)
        assert outcomes["unique"] > 0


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


@pytest.mark.slow
def test_direct_model_equals_reference_on_thousands_of_random_states() -> None:
    """Same status and solutions as the reference on 1000 three-contact states (3 commands each) and 600
    four-contact states (2 each), unique and ambiguous outcomes and jammed force families among them; the direct
    model decides most cases itself, predict (which falls back to the reference) all of them."""
    rng = np.random.default_rng(2027)
    for K, n, per in ((3, 1000, 3), (4, 600, 2)):
        outcomes, families, fallbacks = _compare(rng, n, K, per)
        assert sum(outcomes.values()) >= 0.7 * n * per, (K, outcomes, fallbacks)
        assert min(outcomes["unique"], outcomes["ambiguous"]) > 0, outcomes
        assert families >= 0.1 * n, families


def test_predict_equals_reference_on_degenerate_three_and_four_contact_states() -> None:
    """On degenerate states (parallel and antiparallel normals, coincident contact points, mu = 0, zero lever arms,
    a flat face) predict gives the reference's result (the direct model decides or hands the case over)."""
    rng = np.random.default_rng(12)
    for K in (3, 4):
        outcomes, _, fallbacks = _compare(rng, 12, K, 2, degenerate_state)
        assert sum(outcomes.values()) + fallbacks == 24


@pytest.mark.slow
def test_predict_equals_reference_on_thousands_of_degenerate_states() -> None:
    """The same on 600 degenerate three-contact states and 300 four-contact ones (3 commands each)."""
    rng = np.random.default_rng(13)
    for K, n in ((3, 600), (4, 300)):
        outcomes, _, fallbacks = _compare(rng, n, K, 3, degenerate_state)
        assert sum(outcomes.values()) + fallbacks == 3 * n
        assert sum(outcomes.values()) > 0  # some degeneracies (mu = 0, a zero lever arm) are decided directly


def test_predict_equals_reference_on_boxes_in_channels() -> None:
    """On boxes in channels (floor contacts with parallel normals, walls with antiparallel ones; perturbed sizes,
    positions, tilts, mu and damping: statically indeterminate force families) predict gives the reference's result,
    and so does the direct model where it decides (a tilted box)."""
    rng = np.random.default_rng(14)
    for K in (3, 4):
        outcomes, families, fallbacks = _compare(rng, 12, K, 3, channel_state)
        assert sum(outcomes.values()) + fallbacks == 36
        assert fallbacks > 0


@pytest.mark.slow
def test_predict_equals_reference_on_thousands_of_boxes_in_channels() -> None:
    """The same on 1000 three-contact boxes in channels (3 commands each) and 500 four-contact ones (2 each): jammed
    force families, velocity families (a box free to slide up between parallel walls) and unique motions."""
    rng = np.random.default_rng(15)
    for K, n, per in ((3, 1000, 3), (4, 500, 2)):
        outcomes, families, fallbacks = _compare(rng, n, K, per, channel_state)
        assert sum(outcomes.values()) + fallbacks == n * per
        assert sum(outcomes.values()) > 0 and fallbacks > 0


@pytest.mark.slow
def test_predict_finds_the_physical_velocities_of_the_lcp_on_boxes_in_channels() -> None:
    """On three-contact boxes in channels with unique velocities, every velocity of the LCP enumeration with
    non-negative normal forces is a solution of predict and conversely; the LCP's forces lie in predict's force
    ranges. (The LCP's enumeration of these degenerate states takes seconds and also returns index-set solutions
    with a negative normal force, which are not motions: they are left out.)"""
    rng = np.random.default_rng(16)
    checked = 0
    for _ in range(10):
        state = channel_state(rng, 3)
        v_c = next(commands(state, rng))
        pred = predict(state, v_c)
        if not all(s.velocity_unique for s in pred.solutions):
            continue
        sv = max(1.0, float(np.linalg.norm(v_c)))
        ft = 1e-6 * max(float(np.linalg.norm(state.damping, 2)) * sv, 1.0)
        lcp = [x for x in solve_all(state, v_c) if float(x[1].min()) >= -ft]
        lv = distinct([v for v, _, _ in lcp], 1e-6 * sv)
        assert len(lv) == len(pred.solutions), (pred.status, [s.v_o for s in pred.solutions], lv)
        assert_finds_the_lcp_solutions(pred, lcp, 1e-6 * sv, ft)
        checked += 1
    assert checked >= 8


@pytest.mark.slow
def test_direct_model_finds_the_velocities_of_the_lcp_on_random_three_contact_states() -> None:
    """Every velocity of the Stewart-Trinkle LCP enumeration (an independent model, up to three contacts) is a
    solution of the direct model and conversely; the LCP's forces lie in the direct model's forces (or ranges)."""
    rng = np.random.default_rng(99)
    checked = 0
    for K in (3,):
        for state in states(rng, 60, K):
            for v_c in list(commands(state, rng))[:3]:
                pred = predict_direct(state, v_c)
                if pred is None:
                    continue
                lcp = solve_all(state, v_c)
                sv = max(1.0, float(np.linalg.norm(v_c)))
                ft = 1e-6 * max(float(np.linalg.norm(state.damping, 2)) * sv, 1.0)
                lv = distinct([v for v, _, _ in lcp], 1e-6 * sv)
                assert len(lv) == len(pred.solutions), (pred.status, [s.v_o for s in pred.solutions], lv)
                assert_finds_the_lcp_solutions(pred, lcp, 1e-6 * sv, ft)
                checked += 1
    assert checked >= 100


def test_direct_model_hands_the_channel_and_invalid_input_to_the_reference() -> None:
    """A box in a channel exactly its width (parallel floor contacts with equal friction vectors) is not decided
    directly; invalid input (a command of the wrong shape, non-SPD damping, more than four contacts) neither, and
    predict then raises the reference's InputError."""
    rng = np.random.default_rng(3)
    st = degenerate_state(rng, 3)
    flat = ContactState(tuple(ContactGeometry("B", np.array([0.0, 1.0]), math.pi / 2, 0.0, 0.0, -r, r, 0.5, 1.0, 1.0,
                                              0.3) for r in (np.array([-1.0, 0.5]), np.array([1.0, 0.5]),
                                                             np.array([0.0, 0.5]))), np.eye(3), Pose(0, 0, 0), 1.0)
    assert predict_direct(flat, [0.3, -1.0, 0.1]) is None
    assert predict_direct(st, [1.0, 2.0]) is None
    bad = ContactState(st.contacts, -np.eye(3), st.pose, st.rho)
    assert predict_direct(bad, [1.0, 0.0, 0.0]) is None
    with pytest.raises(forward.InputError):
        predict(bad, [1.0, 0.0, 0.0])
    five = ContactState(st.contacts + st.contacts[:2], np.eye(3), st.pose, st.rho)
    with pytest.raises(_Doubt):
        DirectModel(five)
    with pytest.raises(_Doubt):
        DirectModel(st, tol=2.0)


def test_direct_model_scaled_commands_scale_the_solutions() -> None:
    """The model is positively homogeneous: c v_c gives c times every velocity and force (c = 1e-3, 7, 1e3), and a
    zero command is handed to the reference."""
    rng = np.random.default_rng(21)
    done = 0
    for state in states(rng, 12, 3):
        v_c = rng.normal(size=3)
        base = predict_direct(state, v_c)
        if base is None:
            continue
        for c in (1e-3, 7.0, 1e3):
            got = predict_direct(state, c * v_c)
            assert got is not None and got.status == base.status
            for a, b in zip(got.solutions, base.solutions, strict=True):
                assert a.modes == b.modes
                np.testing.assert_allclose(a.v_o, c * b.v_o, rtol=1e-9, atol=1e-12 * c)
                np.testing.assert_allclose(a.lam_n, c * b.lam_n, rtol=1e-9, atol=1e-12 * c)
        assert predict_direct(state, [0.0, 0.0, 0.0]) is None
        done += 1
    assert done >= 6


def test_adjugate_inverses_equal_numpy_inverses() -> None:
    """_inv3 (plain floats) and _inv3_batched invert 3x3 matrices as numpy does, and refuse singular ones."""
    rng = np.random.default_rng(4)
    A = rng.normal(size=(50, 3, 3))
    np.testing.assert_allclose(_inv3_batched(A), np.linalg.inv(A), rtol=1e-9, atol=1e-9)
    for a in A[:10]:
        np.testing.assert_allclose(np.array(_inv3(a.tolist())), np.linalg.inv(a), rtol=1e-9, atol=1e-9)
    S = A.copy()
    S[3, 2] = S[3, 0] + S[3, 1]
    S[3] = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]
    with pytest.raises(_Doubt):
        _inv3_batched(S)
    with pytest.raises(_Doubt):
        _inv3(S[3].tolist())


def test_triple_products_equal_numpy_determinants() -> None:
    """_det3 (the triple products u_i . (u_j x u_k) of index triples of rows) equals numpy's 3x3 determinants."""
    rng = np.random.default_rng(6)
    u = rng.normal(size=(12, 3))
    trip = rng.integers(0, 12, size=(200, 3))
    np.testing.assert_allclose(_det3(u, trip), np.linalg.det(u[trip]), rtol=1e-12, atol=1e-12)
    assert _det3(u, np.array([[0, 0, 1], [2, 3, 3]])).tolist() == [0.0, 0.0]


def test_damping_doubt_accepts_only_what_damping_defect_accepts() -> None:
    """_damping_doubt is False exactly for symmetric positive definite matrices (as damping_defect decides), and
    True for non-symmetric, indefinite, singular and non-finite ones."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        B = random_spd(rng)
        assert not _damping_doubt(B.tolist()) and damping_defect(B) is None
        C = B - (np.linalg.eigvalsh(B)[0] + rng.uniform(0.01, 1.0)) * np.eye(3)  # indefinite
        assert _damping_doubt(C.tolist()) and damping_defect(C) is not None
    B = np.eye(3)
    B[0, 1] = 1e-6
    assert _damping_doubt(B.tolist())
    assert _damping_doubt(np.diag([1.0, 1.0, 0.0]).tolist())
    assert _damping_doubt(np.diag([1.0, -1.0, 1.0]).tolist())
    assert _damping_doubt(np.diag([1.0, math.inf, 1.0]).tolist())
    assert _damping_doubt(np.diag([-1.0, 1.0, 1.0]).tolist())
