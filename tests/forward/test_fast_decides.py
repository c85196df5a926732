"""The fast path's contract (synth.forward.fast): it decides generic one- and two-contact states exactly as the
reference (synth.forward.reference) does, through every way of passing the data, and hands back the documented cases."""

from __future__ import annotations

import collections
import dataclasses
import functools
import math
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import synth.forward.fast as fast
from synth.errors import InputError
from synth.forward.fast import fallback_reason, predict_fast, predict_floats, predict_status_floats
from synth.forward.fast_systems import _UNIT
from synth.forward.reference import ForwardModel
from synth.forward.results import Prediction
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose

from .states import assert_same_prediction, random_state

Array = NDArray[np.float64]
TOL = 1e-9


def _reference(state: Any, v_c: Any, tol: Any = TOL) -> Prediction:
    return ForwardModel(state, tol=tol).predict(v_c)


def _decides_as_reference(state: Any, v_c: Any, tol: Any = TOL) -> Prediction:
    """predict_fast decides (not None, no fallback reason) and gives the reference's prediction."""
    got = predict_fast(state, v_c, tol=tol)
    assert got is not None, fallback_reason(state, v_c, tol=tol)
    assert_same_prediction(got, _reference(state, v_c, tol), state, np.asarray(v_c, dtype=float))
    return got


def _well_conditioned_spd(rng: np.random.Generator) -> Array:
    A = rng.normal(size=(3, 3))
    return np.asarray(A @ A.T + rng.uniform(0.5, 1.5) * np.eye(3), dtype=float)


@functools.cache
def _generic_cases() -> tuple[tuple[ContactState, Array], ...]:
    """300 random one- and two-contact states (well-conditioned SPD damping, the contacts' rows n', v_f spanning
    decisively: smallest singular value of the normalized rows >= 0.3), each with two random commands and one pushing
    into its contacts (-B^-1 N a + a random part): generic, away from every threshold."""
    rng = np.random.default_rng(2)
    out = []
    n = 0
    while n < 300:
        K = 1 + n % 2
        st = random_state(rng, K, mu_max=1.2)
        st = dataclasses.replace(st, damping=_well_conditioned_spd(rng))
        R = np.hstack([st.N, st.F])
        if np.linalg.svd(R / np.linalg.norm(R, axis=0), compute_uv=False)[-1] < 0.3:
            continue
        n += 1
        W = np.linalg.inv(st.damping)
        out += [(st, rng.normal(size=3)), (st, rng.normal(size=3)),
                (st, -W @ (st.N @ rng.uniform(0.2, 1.0, K)) + 0.3 * rng.normal(size=3))]
    return tuple(out)


def _two_contacts() -> tuple[ContactState, Array]:
    return next(c for c in _generic_cases() if len(c[0].contacts) == 2)


def _sample(k: int) -> list[tuple[ContactState, Array]]:
    """``k`` generic one-contact cases, then ``k`` two-contact ones."""
    cases = _generic_cases()
    ones = [cases[i] for i in range(0, len(cases), max(1, len(cases) // k))][:k]
    twos = [c for c in cases if len(c[0].contacts) == 2]
    return ones + [twos[i] for i in range(0, len(twos), max(1, len(twos) // k))][:k]


# ---------------------------------------------------------------------------------------------
# Generic states: decided, as the reference
# ---------------------------------------------------------------------------------------------


def test_fast_path_decides_generic_states_as_the_reference() -> None:
    """Every generic case is decided (no fallback reason) with the reference's prediction, and every case class of the
    module docstring that generic states reach occurs (one contact: separate, stick, slide+-; two: separate pairs,
    separate with stick / slide, both sliding, the sticking pair's force family)."""
    classes: collections.Counter[tuple[int, tuple[str, ...], bool]] = collections.Counter()
    for i, (st, v) in enumerate(_generic_cases()):
        got = _decides_as_reference(st, v)
        if i % 7 == 0:
            assert fallback_reason(st, v) is None
        for s in got.solutions:
            classes[(len(st.contacts), tuple(sorted(x[:5] for x in s.modes)), s.indeterminate)] += 1
    for cls in [(1, ("separ",), False), (1, ("stick",), False), (1, ("slide",), False),
                (2, ("separ", "separ"), False), (2, ("separ", "stick"), False), (2, ("separ", "slide"), False),
                (2, ("slide", "slide"), False), (2, ("stick", "stick"), True)]:
        assert classes[cls] >= 5, (cls, classes)


def test_fast_path_decides_from_an_empty_damping_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    """The first call (no damping matrix seen before) decides as the reference, and so does the next one."""
    monkeypatch.setattr(fast, "_last_damping", [None])
    for st, v in _sample(4):
        _decides_as_reference(st, v)


def test_predict_floats_and_status_floats_are_predict_fast_on_the_same_floats() -> None:
    """On the contacts' rows (n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu) and the damping rows, predict_floats gives
    predict_fast's prediction exactly and predict_status_floats its status (commands as arrays and as tuples)."""
    for st, v in _sample(150):
        cs = [tuple(float(x) for x in row) for row in st.frame_rows.tolist()]
        a = predict_fast(st, v)
        assert a is not None
        for cmd in (v, tuple(v.tolist())):
            b = predict_floats(st.damping.tolist(), cs, cmd)  # type: ignore[arg-type]
            assert b is not None and b.status == a.status and len(b.solutions) == len(a.solutions)
            for s, t in zip(a.solutions, b.solutions, strict=True):
                assert s.modes == t.modes
                for f in ("v_o", "lam_n", "lam_t", "reaction", "lam_n_range", "lam_t_range"):
                    np.testing.assert_array_equal(getattr(s, f), getattr(t, f))
            assert predict_status_floats(st.damping.tolist(), cs, cmd) == a.status  # type: ignore[arg-type]


def test_predict_floats_refuses_rows_it_cannot_read() -> None:
    """Rows whose v_f is not (n'_y, -n'_x, .) in either component, three contacts, or damping rows that are not 3x3
    are handed back (None) by predict_floats and predict_status_floats."""
    st, v = _two_contacts()
    cs = [tuple(float(x) for x in row) for row in st.frame_rows.tolist()]
    B = st.damping.tolist()
    bad_rows: list[list[tuple[float, ...]]] = []
    for k in (0, 1):
        for j in (3, 4):
            edit = [list(c) for c in cs]
            edit[k][j] += 0.25
            bad_rows.append([tuple(r) for r in edit])
    bad_rows.append(cs + [cs[0]])
    for rows in bad_rows:
        assert predict_floats(B, rows, v) is None  # type: ignore[arg-type]
        assert predict_status_floats(B, rows, v) is None  # type: ignore[arg-type]
    for bad in ([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]], [[1, 0], [0, 1], [0, 0]], [[1.0, 0.0, 0.0]] * 4,
                [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]], [[1.0, 0.0], [0.0, 1.0]],
                [[1.0, 0.0, 0.0], [0.0, 1.0], [0.0, 0.0, 1.0]]):
        assert predict_floats(bad, cs, v) is None  # type: ignore[arg-type]
        assert predict_status_floats(bad, cs, v) is None  # type: ignore[arg-type]


def test_predict_floats_reads_damping_rows_of_any_real_numbers(monkeypatch: pytest.MonkeyPatch) -> None:
    """Damping rows of ints, Fractions, Decimals or numpy scalars (first seen: the damping cache empty) give the
    prediction of the same values as floats."""
    for st, v in _sample(6):
        cs = [tuple(float(x) for x in row) for row in st.frame_rows.tolist()]
        Bi = np.round(st.damping * 8.0) + 8.0 * np.eye(3)  # integers, SPD (diagonally dominant enough)
        assert np.all(np.linalg.eigvalsh(Bi) > 0)
        ref = predict_floats(Bi.tolist(), cs, v)  # type: ignore[arg-type]
        assert ref is not None
        assert_same_prediction(ref, _reference(dataclasses.replace(st, damping=Bi), v),
                               dataclasses.replace(st, damping=Bi), v)
        for conv in (int, Fraction, lambda x: Decimal(int(x)), np.float32, np.int64):
            rows = [[conv(x) for x in r] for r in Bi.tolist()]
            monkeypatch.setattr(fast, "_last_damping", [None])
            got = predict_floats(rows, cs, v)  # type: ignore[arg-type]
            assert got is not None
            assert got.status == ref.status
            for s, t in zip(got.solutions, ref.solutions, strict=True):
                assert s.modes == t.modes
                np.testing.assert_array_equal(s.v_o, t.v_o)
                np.testing.assert_array_equal(s.lam_n, t.lam_n)
            monkeypatch.setattr(fast, "_last_damping", [None])
            assert predict_status_floats(rows, cs, v) == ref.status  # type: ignore[arg-type]


def test_damping_rows_equal_to_the_cached_ones_are_read_as_the_cached_floats() -> None:
    """After a call with float rows, rows of Decimals, Fractions, ints or float32 equal in value to them (the damping
    cache's hit) give the same prediction, bit for bit, instead of computing with the other number type."""
    for st, v in _sample(4):
        cs = [tuple(float(x) for x in row) for row in st.frame_rows.tolist()]
        Bi = np.round(st.damping * 8.0) + 8.0 * np.eye(3)  # integers: exact in every number type below
        ref = predict_floats(Bi.tolist(), cs, v)  # type: ignore[arg-type]
        assert ref is not None
        for conv in (lambda x: Decimal(int(x)), Fraction, int, np.float32):
            predict_floats(Bi.tolist(), cs, v)  # type: ignore[arg-type]  # the cache holds the float rows
            got = predict_floats([[conv(x) for x in r] for r in Bi.tolist()], cs, v)  # type: ignore[arg-type]
            assert got is not None and got.status == ref.status
            for s, t in zip(got.solutions, ref.solutions, strict=True):
                assert s.modes == t.modes
                np.testing.assert_array_equal(s.v_o, t.v_o)
                np.testing.assert_array_equal(s.lam_n, t.lam_n)
                np.testing.assert_array_equal(s.lam_t, t.lam_t)


# ---------------------------------------------------------------------------------------------
# Other ways of passing the same data: the same prediction
# ---------------------------------------------------------------------------------------------


def test_commands_damping_and_tol_of_other_number_types_are_decided_as_the_reference() -> None:
    """Commands as lists, tuples, integer or float32 arrays, damping as nested lists, integer or float32 arrays, and a
    numpy float tol: decided, with the reference's prediction for the same values."""
    for st, v in _sample(8):
        vi = np.round(v * 1000.0).astype(np.int64)
        v32 = v.astype(np.float32)
        for cmd in (v.tolist(), tuple(v.tolist()), vi, vi.tolist(), v32, [int(x) for x in vi[:2]] + [float(v[2])]):
            _decides_as_reference(st, cmd)
        Bi = np.round(st.damping * 8.0).astype(np.int64) + 8 * np.eye(3, dtype=np.int64)
        Bs: list[Any] = [st.damping.tolist(), Bi, Bi.tolist(), st.damping.astype(np.float32),
                         tuple(tuple(r) for r in st.damping.tolist())]
        for B in Bs:
            _decides_as_reference(dataclasses.replace(st, damping=B), v)
        _decides_as_reference(st, v, tol=np.float64(TOL))


@dataclasses.dataclass(frozen=True)
class _SubState(ContactState):
    """A ContactState subclass (the generic path reads its N, F, mu)."""


@dataclasses.dataclass(frozen=True)
class _HalfFriction(ContactState):
    """A ContactState whose friction coefficients are half its contacts' (it overrides mu)."""

    @property
    def mu(self) -> Array:
        return 0.5 * np.array([g.mu for g in self.contacts], dtype=float)


class _DuckContact:
    """A contact with only what ContactState's N, F, mu read: n_prime, v_f, mu."""

    def __init__(self, g: ContactGeometry) -> None:
        self.n_prime, self.v_f, self.mu = g.n_prime, g.v_f, g.mu


class _DuckState:
    """Not a ContactState: contacts (placeholders), damping, N, F, mu as the forward models read them."""

    def __init__(self, st: ContactState, conv: Any = float, scalar_mu: bool = False) -> None:
        self.contacts = tuple(object() for _ in st.contacts)
        self.damping = st.damping
        self.N = [[conv(x) for x in r] for r in st.N.tolist()]
        self.F = [[conv(x) for x in r] for r in st.F.tolist()]
        mu = [conv(x) for x in st.mu.tolist()]
        self.mu: Any = mu[0] if scalar_mu else mu


def test_generic_path_states_are_decided_as_the_reference() -> None:
    """Subclassed states (plain, or overriding mu), exact states of duck-typed contacts, duck-typed states (floats,
    Decimals, a scalar mu for one contact, mu = 0): decided, with the reference's prediction (which reads N, F, mu)."""
    n_changed = n_frictionless = 0
    for st, v in _sample(24):
        variants: list[Any] = [
            _SubState(st.contacts, st.damping, st.pose, st.rho),
            ContactState(tuple(_DuckContact(g) for g in st.contacts), st.damping, st.pose, st.rho),  # type: ignore
            _DuckState(st), _DuckState(st, lambda x: Decimal(repr(x)))]
        if len(st.contacts) == 1:
            variants.append(_DuckState(st, scalar_mu=True))
        frictionless = _DuckState(st)
        frictionless.mu = [0.0] * len(st.contacts)
        # mu = 0 may make a mode system singular: then handed back
        got0 = predict_fast(frictionless, v)  # type: ignore[arg-type]
        if got0 is not None:
            n_frictionless += 1
            assert_same_prediction(got0, _reference(frictionless, v), st, v)
        for var in variants:
            got = _decides_as_reference(var, v)
            assert got.to_dict() == predict_fast(st, v).to_dict()  # type: ignore[union-attr]
        half = _HalfFriction(st.contacts, st.damping, st.pose, st.rho)
        got = _decides_as_reference(half, v)
        n_changed += got.to_dict() != predict_fast(st, v).to_dict()  # type: ignore[union-attr]
    assert n_changed >= 3  # the halved friction matters (sliding forces), and is read from the state
    assert n_frictionless >= 12


def test_contact_geometry_of_other_number_types_is_decided_as_the_reference() -> None:
    """ContactGeometry with n, r as tuples or lists and mu as int, Fraction, Decimal or numpy float: decided, with the
    reference's prediction and that of the float data."""
    for st, v in _sample(12):
        base = predict_fast(st, v)
        assert base is not None
        convs: list[tuple[Any, Any]] = [(tuple, float), (list, Fraction), (tuple, lambda x: Decimal(repr(x))),
                                        (tuple, np.float64), (np.asarray, lambda x: Decimal(repr(x)))]
        for conv_nr, conv_mu in convs:
            gs = tuple(dataclasses.replace(g, n=conv_nr(g.n.tolist()), r=conv_nr(g.r.tolist()), mu=conv_mu(g.mu))
                       for g in st.contacts)
            var = ContactState(gs, st.damping, st.pose, st.rho)
            got = _decides_as_reference(var, v)
            assert got.to_dict() == base.to_dict()
    st, v = _sample(2)[0]
    gs = tuple(dataclasses.replace(g, mu=0) for g in st.contacts)  # an integer zero friction
    _decides_as_reference(ContactState(gs, st.damping, st.pose, st.rho), v)


def test_contacts_through_the_reference_point_are_decided_as_the_reference() -> None:
    """Contacts whose normal passes through the reference point (n'_q = 0) or whose sliding has no lever (v_f_q = 0),
    with mu = 0 and mu > 0, one and two contacts: decided, as the reference."""
    def geo(a: float, r: tuple[float, float], mu: float) -> ContactGeometry:
        n = np.array([math.cos(a), math.sin(a)])
        rr = np.array(r, dtype=float)
        return ContactGeometry("B", n, a, 0.0, 0.0, -rr, rr, 0.5, 1.0, 0.8, mu)

    B = np.array([[2.0, 0.3, 0.1], [0.3, 1.5, -0.2], [0.1, -0.2, 1.0]])
    c = math.cos(1.1), math.sin(1.1)
    pairs = [geo(1.1, (0.7 * c[0], 0.7 * c[1]), 0.0), geo(1.1, (0.7 * c[0], 0.7 * c[1]), 0.4),  # n'_q = 0
             geo(1.1, (-0.7 * c[1], 0.7 * c[0]), 0.0), geo(1.1, (-0.7 * c[1], 0.7 * c[0]), 0.6),  # v_f_q = 0
             geo(math.pi / 2, (0.0, 0.5), 0.3), geo(math.pi / 2, (0.6, 0.0), 0.0)]
    cmds = [np.array(x) for x in ((1.0, -0.4, 0.2), (-0.3, -1.0, 0.5), (0.2, 1.0, -0.3), (1.0, 0.2, -1.0))]
    for g in pairs:
        st = ContactState((g,), B, Pose(0.0, 0.0, 0.0), 0.8)
        assert abs(st.N[2, 0]) < 1e-15 or abs(st.F[2, 0]) < 1e-15
        for v in cmds:
            _decides_as_reference(st, v)
    st2 = ContactState((pairs[4], geo(0.2, (-1.0, 0.4), 0.5)), B, Pose(0.0, 0.0, 0.0), 0.8)
    for v in cmds:
        _decides_as_reference(st2, v)


# ---------------------------------------------------------------------------------------------
# The documented hand-backs: None, with a reason naming the cause
# ---------------------------------------------------------------------------------------------


def _handback(state: Any, v_c: Any, word: str, tol: Any = TOL) -> None:
    assert predict_fast(state, v_c, tol=tol) is None
    reason = fallback_reason(state, v_c, tol=tol)
    assert reason is not None and word in reason, (reason, word)


def _one_contact(mu: float = 0.4, n: tuple[float, float] | None = None, r: tuple[float, float] = (0.3, -0.5),
                 B: Any = None, rho: float = 0.9) -> ContactState:
    nn = np.array(n if n is not None else (math.cos(0.7), math.sin(0.7)), dtype=float)
    rr = np.array(r, dtype=float)
    g = ContactGeometry("B", nn, 0.7, 0.0, 0.0, -rr, rr, 0.5, 1.0, rho, mu)
    return ContactState((g,), np.eye(3) if B is None else B, Pose(0.0, 0.0, 0.0), rho)


def test_invalid_commands_are_handed_back_with_a_reason() -> None:
    """Commands the reference refuses (wrong shape or type, non-numbers, non-finite) and the zero command are handed
    back, the reason naming the command; the reference raises InputError on the invalid ones."""
    st = _one_contact()
    st2 = _two_contacts()[0]
    bad: list[Any] = [[1.0, None, 0.0], [None, 1.0, 0.0], [1.0, 0.0, None], (1.0, 2.0), "abc", {1: 2},
                      np.ones((1, 3)), np.ones((3, 1)), np.array(1.0), np.array([1.0, 2.0]), np.ones(4),
                      np.array([1.0, None, 0.0], dtype=object), np.array([1, 2, 3, 4]), np.ones((1, 3), dtype=int),
                      [1.0, math.inf, 0.0], [math.nan, 0.0, 0.0], np.array([1.0, math.inf, 0.0]),
                      np.array([0.0, math.nan, 0.0])]
    for s in (st, st2):
        for v in bad:
            _handback(s, v, "command")
            with pytest.raises((InputError, TypeError, ValueError)):
                _reference(s, v)
        for v in ([0.0, 0.0, 0.0], np.zeros(3), np.zeros(3, dtype=int)):
            _handback(s, v, "zero")
        for v in ([1e200, 0.0, 1e200], np.array([1e200, -1e200, 0.0]), np.array([1e-200, 0.0, 0.0])):
            _handback(s, v, "command")


def test_invalid_tol_is_handed_back_with_a_reason() -> None:
    """A tol outside (0, 1), of the wrong type or not finite is handed back (even with no contacts), the reason naming
    tol, as the reference refuses it; a valid numpy tol is not."""
    free = ContactState((), np.eye(3), Pose(0.0, 0.0, 0.0), 1.0)
    v = np.array([0.3, -1.0, 0.2])
    for st in (free, _one_contact()):
        for tol in (0.0, -0.0, 1.0, 1.5, -1e-9, math.nan, math.inf, np.float64(0.0), np.float64(1.0),
                    np.float64(1.5), np.float64(-1e-9), 0, 1, 2, True, False, "1e-9", None):
            _handback(st, v, "tol", tol=tol)
            with pytest.raises(InputError):
                _reference(st, v, tol=tol)
        for tol in (np.float64(1e-9), 0.999e-9):
            got = predict_fast(st, v, tol=tol)
            assert got is not None and fallback_reason(st, v, tol=tol) is None
            if st.contacts:
                assert_same_prediction(got, _reference(st, v, tol), st, v)
            else:
                assert got.to_dict() == _reference(st, v, tol).to_dict()


def test_invalid_damping_is_handed_back_with_a_reason() -> None:
    """Damping not exactly symmetric (in each pair), not positive definite (b00 <= 0, the 2x2 minor or the determinant
    negative), not finite, or not 3x3: handed back, the reason naming the damping; the reference refuses each but the
    damping that is symmetric to rounding."""
    not_pd = [np.diag([-1.0, -1.0, 1.0]), np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, -1.0]]),
              np.array([[3.0, 0.5, 2.5], [0.5, 1.0, 2.0], [2.5, 2.0, 1.0]]),
              np.array([[2.0, 0.5, -2.5], [0.5, 1.0, -1.0], [-2.5, -1.0, 2.0]]),
              np.array([[2.0, -1.5, 2.0], [-1.5, 3.0, 1.0], [2.0, 1.0, 2.0]]),
              np.array([[3.0, 2.5, -1.0], [2.5, 3.0, -2.5], [-1.0, -2.5, 3.0]]),
              np.diag([1.0, 1.0, 0.0]), np.diag([0.0, 1.0, 1.0]),
              # singular to rounding: b00 b11 - b01^2 = 0 exactly, the determinant rounds to +3.6e-15
              np.array([[25.0, 10.0, -0.4604265724722594], [10.0, 4.0, -0.18417062898890374],
                        [-0.4604265724722594, -0.18417062898890374, 0.2188232194149646]])]
    cases: list[tuple[Any, str]] = [(B, "positive definite") for B in not_pd]
    for i, j in ((0, 1), (0, 2), (1, 2)):
        B = np.eye(3) + 0.2
        B[i, j] += 1e-14
        cases.append((B, "symmetric"))
    for x in (math.nan, math.inf):
        B = np.eye(3)
        B[1, 2] = B[2, 1] = x
        cases.append((B, "finite"))
    cases += [(np.eye(2), "3x3"), (np.eye(2).tolist(), "3x3"), (np.eye(4), "3x3"), (np.ones(9), "3x3")]
    for st0 in (_one_contact(), _two_contacts()[0]):
        for B, word in cases:
            if isinstance(B, np.ndarray) and B.shape == (3, 3) and np.all(np.isfinite(B)) and word != "symmetric":
                assert np.min(np.linalg.eigvalsh(B)) <= 0.0  # really not positive definite
            st = dataclasses.replace(st0, damping=B)
            for v in ([0.3, -1.0, 0.2], np.array([1.0, 0.5, -0.3])):
                _handback(st, v, "damping")
                _handback(st, v, word)
                if word != "symmetric":  # the reference accepts a damping symmetric to rounding
                    with pytest.raises(InputError):
                        _reference(st, v)


def test_invalid_contact_data_is_handed_back_with_a_reason() -> None:
    """Friction mu < 0 or non-finite contact data (a normal, a lever arm, rho; in a duck-typed state N, F_x, F_y or
    mu) and more than two contacts are handed back, the reason naming the contacts; the reference refuses the invalid
    data."""
    v = np.array([0.3, -1.0, 0.2])
    sts: list[Any] = [_one_contact(mu=-0.1), _one_contact(mu=-1e-300), _one_contact(n=(math.nan, 0.0)),
                      _one_contact(r=(math.inf, 0.0)), _one_contact(mu=math.nan), _one_contact(mu=math.inf)]
    base = _two_contacts()[0]
    for what, k, j, x in (("N", 0, 0, math.nan), ("N", 2, 1, math.inf), ("F", 0, 0, math.nan),
                          ("F", 1, 1, math.nan), ("F", 0, 1, math.inf), ("F", 2, 0, math.nan), ("mu", 0, 1, -0.2),
                          ("mu", 0, 0, math.nan)):
        duck = _DuckState(base)
        if what == "mu":
            duck.mu[j] = x
        else:
            getattr(duck, what)[k][j] = x
        sts.append(duck)
    sts.append(_HalfFriction(tuple(dataclasses.replace(g, mu=-0.3) for g in base.contacts), base.damping,
                             base.pose, base.rho))
    for st in sts:
        _handback(st, v, "contact")
        with pytest.raises(InputError):
            _reference(st, v)
    three = random_state(np.random.default_rng(4), 3)
    _handback(three, v, "contacts")


def test_contact_normals_are_accepted_down_to_the_rounding_allowance() -> None:
    """A normal of length 1 - 1e-9 (the bounds' rounding allowance; |n'| or |v_f| exactly that) is decided as the
    reference; a shorter one (either of |n'|, |v_f| below it) is handed back as not a unit vector."""
    v = np.array([0.4, -1.0, 0.3])
    for r in ((0.6, 0.0), (0.0, 0.6)):  # n = (L, 0): n'_q = L r_y, v_f_q = L r_x; one of |n'|, |v_f| is L
        st = _one_contact(n=(_UNIT, 0.0), r=r)
        assert min(float(np.linalg.norm(st.N)), float(np.linalg.norm(st.F))) == _UNIT
        _decides_as_reference(st, v)
        _handback(_one_contact(n=(_UNIT * (1.0 - 1e-9), 0.0), r=r), v, "unit")
    _handback(_one_contact(n=(0.6, 0.6), r=(1.0, 1.0)), v, "unit")  # |n'| < 1 < |v_f|
    _handback(_one_contact(n=(0.6, 0.6), r=(1.0, -1.0)), v, "unit")  # |v_f| < 1 < |n'|


def test_tiny_commands_are_decided_down_to_the_normal_float_squares() -> None:
    """A command with |v_c|^2 = 2^-1000 (and one of 1e-150) is decided, as the reference; one whose |v_c|^2 leaves the
    range the fast path scales (1e-160, |v_c|^2 = 1e-320) is handed back."""
    for st, _ in _sample(4):
        for v in (np.array([2.0**-500, 0.0, 0.0]), np.array([0.0, -(2.0**-500), 0.0]),
                  np.array([1e-150, -2e-150, 3e-151])):
            _decides_as_reference(st, v)
        _handback(st, np.array([1e-160, 0.0, 0.0]), "command")


# ---------------------------------------------------------------------------------------------
# Thresholds: both sides
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("a", "r", "rho", "mu"), [(0.3, (0.4, -0.2), 0.8, 0.2), (1.2, (-2.0, 2.5), 0.9, 0.7),
                                                   (2.0, (0.1, 0.3), 1.1, 0.0), (4.0, (1.5, -0.5), 0.7, 1.3)])
def test_separation_test_is_decided_outside_its_doubt_band(a: float, r: tuple[float, float], rho: float,
                                                           mu: float) -> None:
    """One contact, a command sliding along it and pressing by X tol (n_hat' . v_hat = -X tol): the separation test
    passes for X <= 1/2, is in doubt (handed back) for 1/2 < X <= c U, and fails decisively above, with
    c = 3 max(|n'|, |v_f|) (1 + mu) and U = sqrt 3 (the bound of the unit row's 1-norm), as the module docstring
    states; decided cases are the reference's."""
    st = _one_contact(mu=mu, n=(math.cos(a), math.sin(a)), r=r, rho=rho)
    n, f = st.N[:, 0], st.F[:, 0]
    Ln, Lf = float(np.linalg.norm(n)), float(np.linalg.norm(f))
    edge = math.sqrt(3.0) * 3.0 * max(Ln, Lf) * (1.0 + mu)
    nh = n / Ln
    t = f - (f @ nh) * nh
    t /= np.linalg.norm(t)
    for sg in (1.0, -1.0):
        for X in (0.0, 0.3, 0.45):
            got = _decides_as_reference(st, sg * t - X * TOL * nh)
            assert [s.modes for s in got.solutions] == [("separate",)]
        for X in (0.6, 1.0, 0.3 * edge, 0.95 * edge):
            _handback(st, sg * t - X * TOL * nh, "threshold")
        for X in (1.05 * edge, 1.5 * edge, 3.0 * edge):
            got = _decides_as_reference(st, sg * t - X * TOL * nh)
            assert [s.modes for s in got.solutions] == [("slide+" if sg > 0 else "slide-",)]


def _diag_state(d: tuple[float, float, float], mu: float = 0.3) -> ContactState:
    """One contact through the reference point (n' = (n_x, n_y, 0)), damping diag(d)."""
    return _one_contact(mu=mu, n=(math.cos(0.4), math.sin(0.4)), r=(0.5 * math.cos(0.4), 0.5 * math.sin(0.4)),
                        B=np.diag(d))


def test_damping_beyond_the_conditioning_limit_is_handed_back() -> None:
    """With Wh = (B / max diag B)^-1, a damping whose |Wh|_1 exceeds 1e-4 / tol is handed back as an ill-conditioned
    damping (whichever row of Wh is large, on or off the diagonal); at exactly 1e-4 / tol it is decided."""
    v = np.array([0.3, -1.0, 0.2])
    s = 2.0**-20  # |Wh|_1 = 2^20 > 1e5
    for d in ((1.0, s, s), (s, 1.0, s), (s, s, 1.0), (s, 1.0, 1.0), (1.0, s, 1.0), (1.0, 1.0, s)):
        _handback(_diag_state(d), v, "damping")
    # Off-diagonal rows: B = I - (1 - delta) u u^T, Wh ~ u u^T / delta, the largest row of Wh the largest |u_i|.
    for u in ((3.0, 2.0, 2.0), (2.0, -3.0, 2.0), (2.0, 2.0, -3.0)):
        uu = np.array(u) / np.linalg.norm(u)
        def wnorm(delta: float, uu: Array = uu) -> float:
            B = np.eye(3) - (1.0 - delta) * np.outer(uu, uu)
            return float(np.max(np.abs(np.linalg.inv(B / np.max(np.diag(B)))).sum(axis=1)))
        for target in (1.15e5, 1.3e5):  # just above the limit
            delta = 1e-5 * wnorm(1e-5) / target
            B = np.eye(3) - (1.0 - delta) * np.outer(uu, uu)
            B = (B + B.T) / 2.0
            assert 1.1e5 < wnorm(delta) < 1.4e5
            for st in (_one_contact(B=B), _one_contact(B=B, r=(-1.0, 1.5)), _two_contacts()[0]):
                _handback(dataclasses.replace(st, damping=B), v, "damping")
    # Exactly at the limit: |Wh|_1 = 2^17 and tol with 1e-4 / tol == 2^17.
    tol = 1e-4 / 2.0**17
    while 1e-4 / tol > 2.0**17:
        tol = math.nextafter(tol, 1.0)
    while 1e-4 / tol < 2.0**17:
        tol = math.nextafter(tol, 0.0)
    assert 1e-4 / tol == 2.0**17
    st = _diag_state((1.0, 1.0, 2.0**-17), mu=0.0)  # Wh = diag(1, 1, 2^17); n', v_f in the (x, y) plane
    for v in (np.array([0.3, -1.0, 0.0]), np.array([1.0, 0.5, 0.0]), np.array([0.3, -1.0, 0.5])):
        _decides_as_reference(st, v, tol=tol)
        _handback(st, v, "damping", tol=math.nextafter(tol, 1.0))
