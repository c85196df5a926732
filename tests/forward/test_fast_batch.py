"""The batched verdict (synth.forward.fast_batch) is sure of a unique two-contact sliding outcome only if predict is."""

from __future__ import annotations

import collections
import itertools

import numpy as np
import pytest

from synth.forward import predict
from synth.forward.fast import predict_fast
from synth.forward.fast_batch import contact_floats, unique_sliding
from synth.forward.reference import ForwardModel
from synth.geometry.state import ContactState

from .states import box_state, commands, polygon_state, random_state, wedge_state

CODES = list(itertools.product((2, 3), repeat=2))
NAMES = {2: "slide+", 3: "slide-"}


def floats(states: list[ContactState]) -> np.ndarray:
    """The states' contacts as the fast path's floats, shape (7, 2, S), from ``n``, ``r``, ``rho``, ``mu``."""
    cols = []
    for st in states:
        g = st.contacts
        cols.append([[float(x) for x in (c.n[0], c.n[1], c.r[0], c.r[1], c.rho, c.mu)] for c in g])
    a = np.array(cols)  # (S, 2, 6)
    nx, ny, rx, ry, rho, mu = (a[:, :, i].T for i in range(6))
    return contact_floats(nx, ny, rx, ry, rho, mu)


def sliding_commands(state: ContactState, rng: np.random.Generator):
    """Commands whose (slide, slide) assignment holds by construction, ``v_c = v_o - B^-1 (l_0 d_0 + l_1 d_1)`` for a
    tangent ``v_o``, with forces and slips from large down to near the forward model's thresholds."""
    N, F, mu = state.N, state.F, state.mu
    W = np.linalg.inv(state.damping)
    t = np.cross(N[:, 0], N[:, 1])  # the velocity keeping both contacts: n'_k . v_o = 0
    for _ in range(3):
        v_o = t * rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-1, 1)
        sl = F.T @ v_o
        d = N - np.sign(sl) * mu * F
        lam = 10.0 ** rng.uniform(-12, 1, 2) * float(np.linalg.norm(v_o))
        yield v_o - W @ (d @ lam)
    yield -W @ (N @ rng.uniform(0.1, 1.0, 2))  # jamming


def _states(rng: np.random.Generator, n: int):
    for i in range(n):
        yield (random_state(rng, 2, mu_max=1.5), polygon_state(rng, 2), random_state(rng, 2, spd=False))[i % 3]


def _check(rng: np.random.Generator, n: int) -> collections.Counter[str]:
    """Every "sure" verdict on ``n`` random states x commands agrees with predict (and the fast path, and the
    reference); count the outcomes."""
    out: collections.Counter[str] = collections.Counter()
    for st in _states(rng, n):
        cs = floats([st])
        for v in itertools.chain(commands(st, rng), sliding_commands(st, rng)):
            pred = predict(st, v)
            unique = pred.status == "unique" and all(m.startswith("slide") for m in pred.solutions[0].modes)
            for code in CODES:
                sure = bool(unique_sliding(cs, st.damping, v, code)[0])
                want = unique and tuple(pred.solutions[0].modes) == (NAMES[code[0]], NAMES[code[1]])
                if sure:
                    assert want, (pred, code)
                    fast = predict_fast(st, v)
                    assert fast is not None and fast.status == "unique"
                    assert tuple(fast.solutions[0].modes) == (NAMES[code[0]], NAMES[code[1]])
                    ref = ForwardModel(st).predict(v)
                    assert ref.status == "unique" and ref.solutions[0].modes == pred.solutions[0].modes
                out["sure" if sure else "unsure, unique" if want else "unsure"] += 1
    return out


@pytest.mark.slow
def test_sure_verdicts_agree_with_predict_on_random_two_contact_states():
    """On random states and commands (sliding ones down to the thresholds) "sure" means predict is unique with
    those modes; and most such cases are decided (the others need the fast path's exact tests, or are near a
    threshold)."""
    out = _check(np.random.default_rng(0), 40)
    assert out["sure"] >= 25 and out["sure"] >= out["unsure, unique"], out


@pytest.mark.slow
def test_sure_verdicts_agree_with_predict_on_thousands_of_states():
    """As above on 3,000 random states (about 25,000 commands x 4 mode pairs)."""
    out = _check(np.random.default_rng(1), 3000)
    assert out["sure"] >= out["unsure, unique"], out


def test_batch_over_states_equals_each_state_alone():
    """The verdict over many states at once is the verdict of each state alone (the scenario axis only batches)."""
    rng = np.random.default_rng(2)
    sts = [box_state(0.3), wedge_state(0.2)]
    for st in sts:
        v = next(sliding_commands(st, rng))
        for code in CODES:
            alone = [bool(unique_sliding(floats([s]), s.damping, v, code)[0]) for s in [st] * 3]
            assert unique_sliding(floats([st] * 3), st.damping, v, code).tolist() == alone


def test_batch_decides_nothing_for_invalid_input():
    """A damping matrix that is not exactly symmetric, a zero or non-finite command, a stick code, non-finite
    contact data or a bad tol: nothing is decided (predict decides, or raises its clear error)."""
    st = box_state(0.3)
    v = next(sliding_commands(st, np.random.default_rng(3)))
    cs = floats([st])
    code = (2, 2)
    good = [c for c in CODES if unique_sliding(cs, st.damping, v, c)[0]]
    assert good, "the box's sliding command is decided for its own modes"
    code = good[0]
    B = st.damping.copy()
    B[0, 1] += 1e-12
    assert not unique_sliding(cs, B, v, code)[0]
    assert not unique_sliding(cs, st.damping, np.zeros(3), code)[0]
    assert not unique_sliding(cs, st.damping, np.array([np.nan, 0.0, 1.0]), code)[0]
    assert not unique_sliding(cs, st.damping, v, (1, code[1]))[0]
    assert not unique_sliding(cs, st.damping, v, code, tol=1.0)[0]
    bad = cs.copy()
    bad[6, 0, 0] = np.inf
    assert not unique_sliding(bad, st.damping, v, code)[0]
    bad = cs.copy()
    bad[6, 1, 0] = -0.1
    assert not unique_sliding(bad, st.damping, v, code)[0]


def _box_sliding(scale_f: tuple[float, float], scale_v: float):
    """The box on the table, a command sliding it with normal forces ``scale_f`` (per unit of the command) and
    sliding speed ``scale_v``: its state, floats, command and modes."""
    st = box_state(0.3)
    N, F, mu = st.N, st.F, st.mu
    W = np.linalg.inv(st.damping)
    t = np.cross(N[:, 0], N[:, 1])
    v_o = scale_v * t / np.linalg.norm(t)
    sl = F.T @ t
    code = tuple(2 if x > 0 else 3 for x in sl)
    d = N - np.sign(sl) * mu * F
    return st, floats([st]), v_o - W @ (d @ np.array(scale_f)), code


@pytest.mark.parametrize("k", [0, 1])
def test_near_threshold_normal_forces_are_left_to_predict(k: int):
    """A normal force of either contact within a factor 2 of the forward model's threshold is not decided here,
    though predict may decide it; 100x above the threshold it is decided."""
    for scale, decided in ((1e-7, True), (1.5e-9, False), (3e-10, False)):
        f = [1.0, 1.0]
        f[k] = scale
        st, cs, v, code = _box_sliding((f[0], f[1]), 1.0)
        assert bool(unique_sliding(cs, st.damping, v, code)[0]) is decided, (scale, k)


def test_near_threshold_sliding_speeds_are_left_to_predict():
    """A sliding speed near the forward model's sticking threshold (3x, 1x: predict says slide, resp. stick) is not
    decided here; 1e5 x above it, it is."""
    for scale, decided in ((1e-4, True), (3e-9, False), (1e-9, False)):
        st, cs, v, code = _box_sliding((1.0, 1.0), scale)
        assert bool(unique_sliding(cs, st.damping, v, code)[0]) is decided, scale
