"""The force split of two sliding contacts (synth.commands.qp.split.unique_force_split).

A command ``v_c = v_t - B^-1 (l_1 d_1 + l_2 d_2)`` with ``l_k >= 0`` and ``d_k = n'_k - sigma_k mu_k v_f_k`` (contact
``k``'s cone edge against its desired sliding) has ``v_o = v_t`` as a quasi-static solution: the damping force
``B (v_c - v_t) = -(l_1 d_1 + l_2 d_2)`` is balanced by normal forces ``lam_n_k = l_k`` with tangential forces
``lam_t_k = -sigma_k mu_k l_k`` on the cone edges. The split searched is ``(l_1, l_2) = m (cos a, sin a)`` on the grid
``m in push * MAGNITUDES``, ``a in ANGLES``, least ``m`` first, then ``a`` nearest ``pi / 4``; the answer is the first
whose forward outcome is unique and in the desired modes. Here: the answer decomposed back into its split (on that
grid, both shares positive), its outcome by the forward model (unique, desired, ``v_o = v_t``, the forces of the split,
the balance), the grid commands before it (none unique and desired), and the inputs that have no answer.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from synth import load_problem
from synth.commands.qp.split import ANGLES, MAGNITUDES, unique_force_split
from synth.forward import predict
from synth.geometry.desired import SLIDING_SENSE, desired_modes, desired_velocity
from synth.geometry.state import ContactState, contact_state
from tests.forward.states import box_state, random_state

ROOT = Path(__file__).resolve().parents[2]


def _separating_alternative() -> tuple[ContactState, np.ndarray, tuple[str, ...]]:
    """Two type-A contacts (mu = 1, anisotropic B) whose plain QP command could also separate one contact."""
    pr = load_problem(ROOT / "tests" / "data" / "two-type-a-separating-alternative.toml")
    st = contact_state(pr)
    v_t = desired_velocity(st.contacts, pr.p1, pr.p2, pr.command.speed, tol=pr.tol)
    return st, v_t, tuple(desired_modes(st.contacts, v_t))


def _box(damping: object) -> tuple[ContactState, np.ndarray, tuple[str, ...]]:
    """The box on the table (mu = 0.3) slid toward +x: both contacts slide+."""
    return box_state(0.3, damping), np.array([1.0, 0.0, 0.0]), ("slide+", "slide+")


_SPD = np.array([[2.0, 0.3, -0.4], [0.3, 1.0, 0.2], [-0.4, 0.2, 0.7]])

#: (name, case, push): cases with an answer; the separating alternative at push 0.3 has none at the least magnitude.
CASES = [("separating-alternative", _separating_alternative, 1.0),
         ("separating-alternative", _separating_alternative, 0.3),
         ("box", lambda: _box(1.0), 0.4), ("box-anisotropic-B", lambda: _box(_SPD), 2.5)]


def _edges(st: ContactState, modes: tuple[str, ...]) -> list[np.ndarray]:
    return [g.n_prime - SLIDING_SENSE[m] * g.mu * g.v_f for g, m in zip(st.contacts, modes, strict=True)]


def _split_of(st: ContactState, v_t: np.ndarray, v_c: np.ndarray, modes: tuple[str, ...]) -> np.ndarray:
    """``(l_1, l_2)`` with ``B (v_t - v_c) = l_1 d_1 + l_2 d_2``, asserting the decomposition is exact."""
    D = np.array(_edges(st, modes)).T
    f = st.damping @ (v_t - v_c)
    lam = np.linalg.lstsq(D, f, rcond=None)[0]
    np.testing.assert_allclose(D @ lam, f, rtol=0, atol=1e-12 * max(1.0, float(np.abs(f).max())))
    return np.asarray(lam)


def _is_desired(st: ContactState, v_c: np.ndarray, modes: tuple[str, ...]) -> bool:
    pred = predict(st, v_c)
    return pred.status == "unique" and tuple(pred.solutions[0].modes) == modes


@pytest.mark.parametrize(("name", "case", "push"), CASES, ids=[f"{c[0]}-push{c[2]}" for c in CASES])
def test_split_command_is_v_t_minus_B_inverse_times_a_grid_split_of_the_cone_edges(name: str, case: object,
                                                                                  push: float) -> None:
    """The answer is v_t - B^-1 (l_1 d_1 + l_2 d_2) with the correct cone edges d_k = n'_k - sigma_k mu_k v_f_k, both
    shares positive, |l| one of push * MAGNITUDES and atan2(l_2, l_1) one of ANGLES; a float64 vector of shape (3,)."""
    st, v_t, modes = case()  # type: ignore[operator]
    v_c = unique_force_split(st, v_t, modes, push)
    assert v_c is not None and v_c.shape == (3,) and v_c.dtype == np.float64
    lam = _split_of(st, v_t, v_c, modes)
    assert lam.min() > 0
    m = float(np.hypot(*lam))
    assert min(abs(m - push * mag) for mag in MAGNITUDES) <= 1e-12 * m
    a = math.atan2(lam[1], lam[0])
    assert float(np.abs(ANGLES - a).min()) <= 1e-12


@pytest.mark.parametrize(("name", "case", "push"), CASES, ids=[f"{c[0]}-push{c[2]}" for c in CASES])
def test_split_commands_outcome_is_unique_desired_and_the_split_balances_the_damping_force(name: str, case: object,
                                                                                           push: float) -> None:
    """The forward model's only solution for the answer is the desired sliding, with v_o = v_t, normal forces equal to
    the split and tangential forces on the cone edges (lam_t = -sigma mu lam_n); they balance the damping force:
    B (v_c - v_o) + sum_k (lam_n_k n'_k + lam_t_k v_f_k) = 0."""
    st, v_t, modes = case()  # type: ignore[operator]
    v_c = unique_force_split(st, v_t, modes, push)
    assert v_c is not None
    pred = predict(st, v_c)
    assert pred.status == "unique"
    sol = pred.solutions[0]
    assert tuple(sol.modes) == modes
    np.testing.assert_allclose(sol.v_o, v_t, rtol=0, atol=1e-9)
    lam = _split_of(st, v_t, v_c, modes)
    np.testing.assert_allclose(sol.lam_n, lam, rtol=1e-9, atol=1e-12)
    for g, m, ln, lt in zip(st.contacts, modes, sol.lam_n, sol.lam_t, strict=True):
        assert lt == pytest.approx(-SLIDING_SENSE[m] * g.mu * ln, rel=1e-9, abs=1e-12)
        assert SLIDING_SENSE[m] * float(g.v_f @ sol.v_o) > 0
    reaction = sum(ln * g.n_prime + lt * g.v_f for g, ln, lt in zip(st.contacts, sol.lam_n, sol.lam_t, strict=True))
    np.testing.assert_allclose(st.damping @ (v_c - sol.v_o) + reaction, 0.0, rtol=0, atol=1e-9)


@pytest.mark.parametrize(("name", "case", "push"), CASES, ids=[f"{c[0]}-push{c[2]}" for c in CASES])
def test_split_is_the_least_push_on_the_grid_then_the_most_even(name: str, case: object, push: float) -> None:
    """No grid command of smaller magnitude, nor of the same magnitude at an angle nearer pi/4, has a unique desired
    outcome (forward model); with the separating alternative at push 0.3 the least magnitude has none at all."""
    st, v_t, modes = case()  # type: ignore[operator]
    v_c = unique_force_split(st, v_t, modes, push)
    assert v_c is not None
    lam = _split_of(st, v_t, v_c, modes)
    m, a = float(np.hypot(*lam)), math.atan2(lam[1], lam[0])
    W = np.linalg.inv(st.damping)
    d1, d2 = _edges(st, modes)
    for mag in MAGNITUDES:
        for b in ANGLES:
            if push * mag < m * (1 - 1e-12) or (abs(push * mag - m) <= 1e-12 * m
                                               and abs(b - np.pi / 4) < abs(a - np.pi / 4) - 1e-12):
                assert not _is_desired(st, v_t - push * mag * W @ (np.cos(b) * d1 + np.sin(b) * d2), modes)
    if push == 0.3 and name == "separating-alternative":
        assert m > push * MAGNITUDES[0] * (1 + 1e-9)


def test_no_split_when_the_desired_motion_does_not_slide_the_contacts() -> None:
    """The box held still (v_t = 0) slides neither contact: every grid command's outcome is unique but sticks both
    (v_o = 0 with the reactions on the cone edges), so no command gives the sliding modes asked for: None."""
    st, _, _ = _box(1.0)
    v_t = np.zeros(3)
    for modes in [("slide+", "slide-")]:
        d1, d2 = _edges(st, modes)
        for a in (ANGLES[0], ANGLES[-1]):
            pred = predict(st, v_t - 0.1 * (np.cos(a) * d1 + np.sin(a) * d2))
            assert pred.status == "unique" and tuple(pred.solutions[0].modes) == ("stick", "stick")
        assert unique_force_split(st, v_t, modes, 1.0) is None


def test_no_split_unless_the_modes_are_two_sliding_ones() -> None:
    """One sliding contact, or two of which one sticks, have no force split to search: None."""
    box, v_t, _ = _box(1.0)
    one = ContactState(box.contacts[:1], box.damping, box.pose, box.rho)
    for mode in ("slide+", "slide-"):
        assert unique_force_split(one, v_t, (mode,), 1.0) is None
    for modes in [("stick", "slide+"), ("slide+", "stick"), ("stick", "stick")]:
        assert unique_force_split(box, v_t, modes, 1.0) is None


def test_modes_must_name_the_states_contacts_one_to_one() -> None:
    """Two modes for a state of three contacts are refused (ValueError), not paired with the first two."""
    st = random_state(np.random.default_rng(1), 3)
    with pytest.raises(ValueError):
        unique_force_split(st, np.zeros(3), ("slide+", "slide-"), 1.0)
