"""Tests of the plain-float fast path (synth.forward.fast) against the reference enumeration (synth.forward)."""

from __future__ import annotations

import collections
import dataclasses
import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import synth.forward as forward
import synth.forward.fast_systems as fast_systems
from synth.errors import InputError
from synth.forward import predict
from synth.forward.fast import fallback_reason, predict_fast
from synth.forward.reference import ForwardModel
from synth.forward.results import Prediction, Solution
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose

from .states import assert_same_prediction, box_state, lever_state, polygon_state, random_spd, random_state, wedge_state

Array = NDArray[np.float64]
RTOL = 1e-9


# ---------------------------------------------------------------------------------------------
# Comparison with the reference
# ---------------------------------------------------------------------------------------------


def _close(a: Any, b: Any, scale: float) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    with np.errstate(invalid="ignore"):
        return bool(np.all((a == b) | (np.abs(a - b) <= RTOL * scale)))


def assert_same(fast: Prediction, ref: Prediction, state: ContactState, v_c: Array) -> None:
    """Same status and the same solutions, in order: modes, flags exactly; values to 1e-9 relative."""
    assert isinstance(fast, Prediction) and isinstance(ref, Prediction)
    assert fast.status == ref.status, (fast.status, ref.status)
    assert len(fast.solutions) == len(ref.solutions)
    sv = float(np.linalg.norm(v_c))
    beta = float(np.max(np.diag(np.asarray(state.damping))))
    for a, b in zip(fast.solutions, ref.solutions, strict=True):
        assert isinstance(a, Solution)
        assert a.modes == b.modes, (a.modes, b.modes)
        assert a.indeterminate == b.indeterminate
        assert a.v_o_range is None and b.v_o_range is None
        for name in ("v_o", "normal_speed", "sliding_speed"):
            assert _close(getattr(a, name), getattr(b, name), sv), (name, getattr(a, name), getattr(b, name))
        finite = [x for x in (b.lam_n_range, b.lam_t_range) if x is not None]
        sf = max([beta * sv, float(np.max(np.abs(b.lam_n))), float(np.max(np.abs(b.lam_t)))]
                 + [float(np.max(np.abs(np.where(np.isfinite(r), r, 0.0)))) for r in finite])
        for name in ("lam_n", "lam_t", "reaction", "lam_n_range", "lam_t_range"):
            assert _close(getattr(a, name), getattr(b, name), sf), (name, getattr(a, name), getattr(b, name))
        assert a.residual <= 1e-9 * sf and b.residual <= 1e-9 * sf


# ---------------------------------------------------------------------------------------------
# States and commands
# ---------------------------------------------------------------------------------------------


def states(rng: np.random.Generator, n: int) -> Iterator[ContactState]:
    """Random states with one and two contacts: random normals and lever arms (SPD or scalar
    damping), random polygons (types A and B), the box on the table, the wedge and the lever."""
    for i in range(n):
        K = 1 + i % 2
        kind = (i // 2) % 5
        if kind == 0:
            yield random_state(rng, K, mu_max=1.5)
        elif kind == 1:
            yield polygon_state(rng, K)
        elif kind == 2:
            yield random_state(rng, K, mu_max=1.5, spd=False)
        elif K == 2:
            yield box_state(float(rng.uniform(0.0, 1.5)), damping=random_spd(rng).tolist()) if kind == 3 else \
                wedge_state(float(rng.uniform(0.0, 1.5)), phi=float(rng.uniform(0.05, 0.4)))
        else:
            yield lever_state(float(rng.uniform(0.0, 1.5)))


def commands(state: ContactState, rng: np.random.Generator) -> Iterator[tuple[str, Array]]:
    """Random commands, and commands tangent to a contact, pulling away, pushing in, exactly on a
    friction-cone edge (and 1e-13 off it), on the edges of the pair's cones, jamming, zero."""
    K = len(state.contacts)
    B = np.asarray(state.damping)
    N, F, mu = state.N, state.F, state.mu
    v = rng.normal(size=3)
    yield "random", v * 10.0 ** rng.uniform(-2, 2)
    yield "random", rng.normal(size=3)
    for k in range(K):
        n = N[:, k]
        t = v - (n @ v) / (n @ n) * n
        yield "tangent", t
        yield "pull", t + rng.uniform(0.1, 2.0) * n
        yield "push", t - rng.uniform(0.1, 2.0) * n
        for sg in (-1.0, 1.0):
            edge = -np.linalg.solve(B, n + sg * mu[k] * F[:, k])
            yield "edge", edge
            yield "edge", edge + 1e-13 * np.linalg.norm(edge) * F[:, k] * rng.choice([-1.0, 1.0])
    if K == 2:
        yield "tangent", np.asarray(np.cross(N[:, 0], N[:, 1]), dtype=float) * rng.normal()
        s0, s1 = rng.choice([-1.0, 1.0], size=2)
        e = (N[:, 0] + s0 * mu[0] * F[:, 0]) * rng.uniform(0.1, 1) + (N[:, 1] + s1 * mu[1] * F[:, 1]) * rng.uniform(
            0.1, 1)
        yield "edge2", np.asarray(-np.linalg.solve(B, e), dtype=float)
        yield "jam", np.asarray(-np.linalg.solve(B, N[:, 0] + N[:, 1]), dtype=float)
    yield "zero", np.zeros(3)


# ---------------------------------------------------------------------------------------------
# The fast path gives the reference's result
# ---------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_fast_path_equals_reference_on_thousands_of_random_states() -> None:
    """Same status and solutions (modes, v_o, lam_n, lam_t, ranges) as the reference, 1 and 2 contacts."""
    rng = np.random.default_rng(2024)
    kinds: collections.Counter[str] = collections.Counter()
    fallbacks: collections.Counter[str] = collections.Counter()
    statuses: collections.Counter[str] = collections.Counter()
    n_family = n_ambiguous_k = 0
    for state in states(rng, 1500):
        ref = ForwardModel(state)
        for kind, v_c in commands(state, rng):
            kinds[kind] += 1
            fast = predict_fast(state, v_c)
            if fast is None:
                fallbacks[kind] += 1
                assert fallback_reason(state, v_c) is not None
                continue
            r = ref.predict(v_c)
            assert_same(fast, r, state, v_c)
            statuses[r.status] += 1
            n_family += any(s.indeterminate for s in r.solutions)
            n_ambiguous_k += r.status == "ambiguous" and len(state.contacts) == 2
    assert statuses["unique"] > 4000 and statuses["ambiguous"] > 400 and n_ambiguous_k > 100, statuses
    assert n_family > 400  # statically indeterminate sticking pairs, decided by the fast path
    assert fallbacks["zero"] == kinds["zero"]  # a zero command is always the reference's
    for kind in ("random", "tangent", "pull", "push", "jam"):  # degenerate or borderline cases only
        assert fallbacks[kind] <= 0.05 * kinds[kind], (kind, fallbacks[kind], kinds[kind])
    for kind in ("tangent", "edge", "edge2"):  # boundary cases are decided by the fast path too
        assert fallbacks[kind] < kinds[kind], (kind, fallbacks[kind], kinds[kind])


def test_fast_path_equals_reference_on_the_named_cases() -> None:
    """Box, wedge and lever with the commands of the forward-model tests and the benchmark."""
    cmds = [[1, -0.5, 0], [0.2, -1, 0], [0, 1, 0], [-1, -0.4, 0.2], [0.3, -1.0, 0.5], [0.1, -1, 0], [1, 0, 0],
            [0, -1, 0.3], [0, -1, 1.0], [21 / 19, -17 / 19, 12 / 19], [1e-7, -1, 0], [1e6, -3e5, 2e5]]
    cases = [box_state(0.3), box_state(0.0), box_state(1.2, damping=[[2, 0.3, 0], [0.3, 1, 0.1], [0, 0.1, 0.5]]),
             wedge_state(1.0), wedge_state(0.05), wedge_state(0.3), lever_state(1.5), lever_state(0.2)]
    decided = 0
    for state in cases:
        for v in cmds:
            v_c = np.array(v, dtype=float)
            fast = predict_fast(state, v_c)
            if fast is not None:
                assert_same(fast, ForwardModel(state).predict(v_c), state, v_c)
                decided += 1
    assert decided >= 0.8 * len(cases) * len(cmds)


@pytest.mark.slow
def test_generic_inverse_path_equals_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the determinant bounds disabled every assignment is decided from its explicit inverse."""
    monkeypatch.setattr(fast_systems, "_CHEAP", False)
    rng = np.random.default_rng(77)
    n = 0
    for state in states(rng, 200):
        ref = ForwardModel(state)
        for _, v_c in commands(state, rng):
            fast = predict_fast(state, v_c)
            if fast is not None:
                assert_same(fast, ref.predict(v_c), state, v_c)
                n += 1
    assert n > 1000


@pytest.mark.slow
def test_fast_path_is_invariant_to_scaling_like_the_reference() -> None:
    """Scaling v_c by 1e-6 or 1e6 and B by 1e3 keeps the fast path equal to the reference."""
    rng = np.random.default_rng(5)
    for state in states(rng, 50):
        for _, v_c in commands(state, rng):
            for st, v in ((state, 1e-6 * v_c), (state, 1e6 * v_c),
                          (dataclasses.replace(state, damping=np.asarray(state.damping) * 1e3), v_c)):
                fast = predict_fast(st, v)
                if fast is not None:
                    assert_same(fast, ForwardModel(st).predict(v), st, v)


# ---------------------------------------------------------------------------------------------
# Degenerate cases go to the reference
# ---------------------------------------------------------------------------------------------


def _same_point_state(rng: np.random.Generator) -> ContactState:
    """Two contacts at one point: n'_0, v_f_0, n'_1, v_f_1 span a plane (rank-deficient sticking pair)."""
    r = rng.normal(size=2)
    cs = []
    for a in (0.3, 2.0):
        n = np.array([math.cos(a), math.sin(a)])
        cs.append(ContactGeometry("B", n, a, 0.0, 0.0, -r, r, 0.5, 1.0, 0.8, 0.4))
    return ContactState(tuple(cs), np.eye(3), Pose(0.0, 0.0, 0.0), 0.8)


def degenerate_cases() -> Iterator[tuple[str, ContactState, Any]]:
    rng = np.random.default_rng(3)
    box = box_state(0.3)
    yield "zero command", box, [0.0, 0.0, 0.0]
    yield "zero command", lever_state(0.5), np.zeros(3)
    yield "velocity family (n'^T B^-1 e = 0)", lever_state(10 / 9), [1.0, 0.0, 0.0]
    yield "rank-deficient sticking pair", _same_point_state(rng), [0.2, -1.0, 0.1]
    yield "face contact pushed along its cone edge", box, [0.3, -1.0, 0.0]
    yield "three contacts", random_state(rng, 3), [0.0, -1.0, 0.0]
    yield "damping symmetric only to rounding", dataclasses.replace(
        box, damping=np.array([[1.0, 1e-14, 0], [0, 1, 0], [0, 0, 1]])), [1.0, -0.5, 0.0]
    yield "bad command", box, [1.0, math.nan, 0.0]
    yield "bad command", box, [1.0, 2.0]
    yield "bad command", box, "abc"
    yield "damping not positive definite", dataclasses.replace(box, damping=np.diag([1.0, -1.0, 1.0])), [0, -1, 0]


@pytest.mark.parametrize(("name", "state", "v_c"), list(degenerate_cases()), ids=lambda x: x if isinstance(x, str)
                         else None)
def test_degenerate_cases_fall_back_to_the_reference(name: str, state: ContactState, v_c: Any) -> None:
    """Degenerate or invalid cases are handed to the reference, and predict gives exactly its result (three or more
    contacts: the pruned model's, the reference's to rounding)."""
    assert predict_fast(state, v_c) is None
    assert fallback_reason(state, v_c) is not None
    try:
        ref = predict(state, v_c, method="reference")
    except InputError as exc:
        with pytest.raises(InputError, match=str(exc)[:30].replace("(", r"\(").replace("[", r"\[")):
            predict(state, v_c)
        return
    if len(state.contacts) > 2:  # predict's path for K = 3, 4 is the direct model (test_forward_direct.py)
        assert_same_prediction(predict(state, v_c), ref, state, np.asarray(v_c, dtype=float))
        return
    assert predict(state, v_c).to_dict() == ref.to_dict()


def test_sticking_pair_fallbacks_are_rare_away_from_the_boundaries() -> None:
    """Random commands on random two-contact states are decided by the fast path almost always."""
    rng = np.random.default_rng(11)
    n = fall = 0
    for _ in range(300):
        state = random_state(rng, 2, mu_max=1.2)
        for _ in range(3):
            n += 1
            fall += predict_fast(state, rng.normal(size=3)) is None
    assert fall <= 0.05 * n


# ---------------------------------------------------------------------------------------------
# predict() uses the fast path; results are ordinary Prediction / Solution objects
# ---------------------------------------------------------------------------------------------


def test_predict_uses_the_fast_path_for_up_to_two_contacts(monkeypatch: pytest.MonkeyPatch) -> None:
    """predict() does not build the reference model when the fast path decides; method="reference" does."""
    calls = []

    def spy(state: ContactState, *, tol: float = 1e-9) -> ForwardModel:
        calls.append(state)
        return ForwardModel(state, tol=tol)

    monkeypatch.setattr(forward, "forward_model", spy)
    st = box_state(0.3)
    sol = predict(st, [1.0, -0.5, 0.0]).unique()
    assert sol.modes == ("slide+", "slide+") and not calls
    ref = predict(st, [1.0, -0.5, 0.0], method="reference").unique()
    assert len(calls) == 1 and ref.modes == sol.modes
    predict(st, [0.3, -1.0, 0.0])  # the cone edge of the face contact: the reference decides
    assert len(calls) == 2
    monkeypatch.setattr(forward, "DEFAULT_METHOD", "reference")  # as SYNTH_FORWARD=reference sets it
    predict(st, [1.0, -0.5, 0.0])
    assert len(calls) == 3


def test_predict_rejects_an_unknown_method() -> None:
    """An unknown method name raises InputError naming the valid ones."""
    with pytest.raises(InputError, match="method must be one of auto, reference"):
        predict(box_state(), [1.0, -0.5, 0.0], method="fast")


def test_fast_results_are_ordinary_frozen_prediction_and_solution_objects() -> None:
    """Same classes, float64 arrays of the reference's shapes, frozen, JSON-ready, equal to the reference's dict."""
    for st, v in ((box_state(0.3), [0.2, -1.0, 0.0]), (wedge_state(1.0), [0.0, -1.0, 0.3]),
                  (lever_state(0.5), [0.5, -1.0, 0.2]), (ContactState((), np.eye(3), Pose(0, 0, 0), 1.0), [1, 2, 3])):
        fast = predict_fast(st, np.array(v, dtype=float))
        assert fast is not None and type(fast) is Prediction
        ref = predict(st, v, method="reference")
        K = len(st.contacts)
        for a, b in zip(fast.solutions, ref.solutions, strict=True):
            assert type(a) is Solution
            for name in ("v_o", "lam_n", "lam_t", "reaction", "normal_speed", "sliding_speed", "lam_n_range",
                         "lam_t_range"):
                x, y = getattr(a, name), getattr(b, name)
                assert (x is None) == (y is None)
                if x is not None:
                    assert isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == y.shape, name
            assert a.lam_n.shape == (K,)
            with pytest.raises(dataclasses.FrozenInstanceError):
                a.modes = ()  # type: ignore[misc]
        json.dumps(fast.to_dict(), allow_nan=False)
        d, e = fast.to_dict(), ref.to_dict()
        assert d["status"] == e["status"] and [s["modes"] for s in d["solutions"]] == [s["modes"] for s in
                                                                                       e["solutions"]]
        assert fast == fast


def test_residual_is_the_balance_residual() -> None:
    """Solution.residual is |B (v_c - v_o) + reaction| at rounding level, in both paths."""
    rng = np.random.default_rng(8)
    for state in states(rng, 40):
        for _, v_c in commands(state, rng):
            for method in ("auto", "reference"):
                for s in predict(state, v_c, method=method).solutions:
                    scale = float(np.linalg.norm(np.asarray(state.damping) @ v_c)) + 1e-300
                    assert s.residual <= 1e-10 * max(scale, float(np.max(np.abs(s.lam_n), initial=0.0))), method
