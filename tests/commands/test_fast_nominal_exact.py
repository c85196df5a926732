"""The Controller's plain-float nominal QP (synth.commands.qp.fast_nominal): on generic random states it decides (a
command, not None), the command is the general path's (synthesize_from_state) exactly, and it meets first principles
(the forward model slides at v_t in the desired modes, the forces balance the damping, the targets spend the push);
its documented hand-backs and errors hold on both sides."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import synth.forward as forward
from synth._types import Vec3
from synth.commands.qp import tracking
from synth.commands.qp.fast_nominal import (
    nominal_command_scalars,
    nominal_units,
    two_contact_command_scalars,
    two_contact_units,
)
from synth.commands.qp.kkt_point import NAME
from synth.commands.result import Command
from synth.errors import IllPosedError, SynthError
from synth.forward import predict
from synth.geometry.state import ContactState
from tests.commands.test_control_rate import _outcome, _tangent_motion
from tests.forward.states import random_state

SPEED, PUSH = 0.7, 0.4  # v = max(speed, push) != 1


def _with_damping(st: ContactState, rng: np.random.Generator) -> ContactState:
    """``st`` with a random SPD damping of random scale whose largest diagonal entry is at a random index."""
    A = rng.normal(size=(3, 3))
    B = A @ A.T + 0.2 * np.eye(3)
    k = int(rng.integers(0, 3))
    B[k, k] += 3.0 * float(np.max(np.diag(B)))
    return ContactState(st.contacts, B * 10.0 ** rng.uniform(-2, 2), st.pose, st.rho)


def _vec3(v: np.ndarray) -> Vec3:
    """``v`` (3,) as a tuple of plain floats."""
    return (float(v[0]), float(v[1]), float(v[2]))


def _case(rng: np.random.Generator, K: int) -> tuple[ContactState, tuple[Any, ...], Vec3, Vec3]:
    """A random ``K``-contact state (random damping), its contact floats, ``p1`` and a goal 2 away along a motion
    tangent to every contact."""
    st = _with_damping(random_state(rng, K), rng)
    p1 = st.pose.generalized(st.rho)
    p2 = p1 + 2.0 * _tangent_motion(rng, st)
    return st, tuple(g.scalars for g in st.contacts), _vec3(p1), _vec3(p2)


def _same(a: Command, b: Command) -> None:
    """``a`` and ``b`` are the same command, bit for bit (vectors, modes, details, solver name)."""
    np.testing.assert_array_equal(a.v_c, b.v_c)
    np.testing.assert_array_equal(a.v_t, b.v_t)
    np.testing.assert_array_equal(a.v_f, b.v_f)
    assert a.desired_modes == b.desired_modes and a.method == b.method
    assert repr(a.details) == repr(b.details)
    assert a.solver is not None and b.solver is not None and a.solver.name == b.solver.name


def _first_principles(st: ContactState, c: Command, push: float) -> None:
    """The forward model at ``v_c`` slides every contact in its desired mode at ``v_o = v_t`` (1e-9), the
    command's forces ``lam_k`` along ``d_k = n'_k - sigma_k mu_k v_f_k`` balance the damping,
    ``B (v_c - v_t) + sum_k lam_k d_k = 0``, and the targets' reaction spends the push, ``|B^-1 sum t_k d_k| =
    push``; the minimum force and speed are zero (the nominal QP has none)."""
    sig = {"slide+": 1.0, "slide-": -1.0}
    D = np.array([g.n_prime - sig[m] * g.mu * g.v_f for g, m in zip(st.contacts, c.desired_modes, strict=True)])
    lam = np.array(c.details["lam"][0])
    tg = np.array(c.details["targets"])
    scale = float(np.linalg.norm(st.damping @ c.v_c)) + float(np.linalg.norm(st.damping @ c.v_t))
    np.testing.assert_allclose(st.damping @ (c.v_c - c.v_t) + D.T @ lam, 0.0, atol=1e-9 * scale)
    assert float(np.linalg.norm(st.W @ (D.T @ tg))) == pytest.approx(push, rel=1e-9)
    assert c.details["f_min"] == [0.0] * len(st.contacts) and c.details["s_min"] == [0.0] * len(st.contacts)
    pred = predict(st, c.v_c)
    if pred.status == "unique":
        assert tuple(pred.solutions[0].modes) == c.desired_modes
        np.testing.assert_allclose(pred.solutions[0].v_o, c.v_t, atol=1e-9 * float(np.linalg.norm(c.v_c)))


def test_one_contact_fast_path_decides_and_is_the_general_path_and_the_physics() -> None:
    """On 150 random one-contact states and dampings (largest diagonal entry anywhere, scale 1e-2..1e2) the fast path
    with its default weight and tolerance gives synthesize_from_state's command bit for bit wherever that one comes
    from the KKT point (>= 90 % of them), and it meets the forward model and the force balance."""
    rng = np.random.default_rng(21)
    decided = total = 0
    for _ in range(150):
        st, gs, p1, p2 = _case(rng, 1)
        units = nominal_units(st.damping, st.W, SPEED, PUSH)
        try:
            ref = tracking.synthesize_from_state(st, np.array(p2), speed=SPEED, push=PUSH, predict=False)
        except SynthError as exc:
            with pytest.raises(type(exc)):
                nominal_command_scalars(gs, p1, p2, (1.0, 1.0), units)
            continue
        c = nominal_command_scalars(gs, p1, p2, (1.0, 1.0), units)
        if ref.solver is None or ref.solver.name != NAME:
            assert c is None
            continue
        total += 1
        assert c is not None
        decided += 1
        _same(c, ref)
        _first_principles(st, c, PUSH)
    assert total >= 100 and decided == total


def test_nominal_command_of_two_contacts_is_the_general_nominal_command() -> None:
    """Two contacts without the ambiguity check: nominal_command_scalars with beta (1, 2) gives the general path's
    plain nominal QP command (maximize_margin=False) bit for bit, its forces balancing the damping."""
    rng = np.random.default_rng(22)
    decided = 0
    for _ in range(60):
        st, gs, p1, p2 = _case(rng, 2)
        units = nominal_units(st.damping, st.W, SPEED, PUSH)
        try:
            ref = tracking.synthesize_from_state(st, np.array(p2), speed=SPEED, push=PUSH, beta=(1.0, 2.0),
                                                 maximize_margin=False, predict=False)
        except SynthError:
            continue
        c = nominal_command_scalars(gs, p1, p2, (1.0, 2.0), units)
        if ref.solver is None or ref.solver.name != NAME or "stick" in ref.desired_modes:
            continue
        assert c is not None
        _same(c, ref)
        _first_principles(st, c, PUSH)
        decided += 1
    assert decided >= 20


def _general(st: ContactState, p2: Any, **kw: Any) -> Command | None:
    """synthesize_from_state's two-contact command where it keeps the KKT-point nominal command (its forward outcome
    at the problem's units not ambiguous), else None (the margin QP is not run: that is the fast path's hand-back)."""
    nom = tracking.synthesize_from_state(st, np.asarray(p2), speed=SPEED, push=PUSH, beta=(1.0, 2.0),
                                         maximize_margin=False, predict=False, **kw)
    if nom.solver is None or nom.solver.name != NAME or predict(st, nom.v_c).status == "ambiguous":
        return None
    ref = tracking.synthesize_from_state(st, np.asarray(p2), speed=SPEED, push=PUSH, beta=(1.0, 2.0), predict=False,
                                         **kw)
    return None if "auto_margin" in ref.details or ref.solver is None or ref.solver.name != NAME else ref


def test_two_contact_fast_path_decides_where_the_outcome_is_unique_and_is_the_general_path() -> None:
    """On 120 random two-contact states the fast path returns a command wherever the general path keeps its
    KKT-point nominal command and the forward model's outcome there is unique (>= 90 % of those; else None), that
    command is the general path's bit for bit, and its outcome is not ambiguous."""
    rng = np.random.default_rng(23)
    decided = unique = 0
    for _ in range(120):
        st, gs, p1, p2 = _case(rng, 2)
        units = two_contact_units(st.damping, st.W, SPEED, PUSH)
        try:
            ref = _general(st, p2)
        except SynthError:
            continue
        c = two_contact_command_scalars(gs, p1, p2, (1.0, 2.0), units)
        if ref is not None and predict(st, ref.v_c).status == "unique" and "stick" not in ref.desired_modes:
            unique += 1
            decided += c is not None
        if c is None:
            continue
        assert predict(st, c.v_c).status != "ambiguous"
        if ref is not None:
            _same(c, ref)
    assert unique >= 30 and decided >= 0.9 * unique, (decided, unique)


def test_units_are_the_general_paths_units() -> None:
    """The fast path's units are tracking._units' (b = max diag B wherever the largest entry is, v = max(speed,
    push)), W in them is b B^-1; the two-contact inner units are those of the state with its damping scaled by
    1 / b (with_damping_scaled), B_rows that scaled damping."""
    rng = np.random.default_rng(24)
    for k in range(6):
        st = random_state(rng, 2)
        A = rng.normal(size=(3, 3))
        B = A @ A.T + 0.2 * np.eye(3)
        B[k % 3, k % 3] += 5.0
        B[(k + 1) % 3, k % 3] = B[k % 3, (k + 1) % 3] = 0.3 * float(B[k % 3, k % 3])
        st = ContactState(st.contacts, B, st.pose, st.rho)
        speed, push = (0.7, 0.4) if k % 2 else (0.3, 0.9)
        b, v = tracking._units(st, speed, push)
        u = nominal_units(st.damping, st.W, speed, push)
        assert (u.b, u.v, u.speed, u.push) == (b, v, speed, push)
        np.testing.assert_allclose(np.array(u.W_rows), st.W * b, rtol=1e-15, atol=0)
        t = two_contact_units(st.damping, st.W, speed, push)
        assert (t.b, t.v) == (b, v)
        sc = st.with_damping_scaled(1.0 / b)
        bi, vi = tracking._units(sc, speed / v, push / v)
        assert (t.inner.b, t.inner.v, t.inner.speed, t.inner.push) == (bi, vi, speed / v, push / v)
        np.testing.assert_array_equal(np.array(t.B_rows), sc.damping)
        np.testing.assert_allclose(np.array(t.inner.W_rows), sc.W * bi, rtol=1e-15, atol=0)


def test_two_contact_fast_path_hands_back_when_the_reference_forward_model_is_asked_for(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """With SYNTH_FORWARD asking for the reference model the two-contact fast path returns None (the state path runs
    the reference); with the default "auto" the same call returns the command."""
    rng = np.random.default_rng(25)
    for _ in range(40):
        st, gs, p1, p2 = _case(rng, 2)
        units = two_contact_units(st.damping, st.W, SPEED, PUSH)
        try:
            c = two_contact_command_scalars(gs, p1, p2, (1.0, 2.0), units)
        except SynthError:
            continue
        if c is not None:
            break
    else:
        raise AssertionError("no decided case")
    assert forward.DEFAULT_METHOD == "auto"
    monkeypatch.setattr(forward, "DEFAULT_METHOD", "reference")
    assert two_contact_command_scalars(gs, p1, p2, (1.0, 2.0), units) is None
    monkeypatch.setattr(forward, "DEFAULT_METHOD", "auto")
    again = two_contact_command_scalars(gs, p1, p2, (1.0, 2.0), units)
    assert again is not None
    _same(again, c)


@pytest.mark.parametrize("K", [1, 2])
def test_goal_tolerance_is_the_callers_and_defaults_to_the_general_paths(K: int) -> None:
    """A goal 0.3 away: with tol 0.5 the start counts as at the goal (IllPosedError, as synthesize_from_state with
    tol 0.5), with tol 0.2 it does not; with the default tolerance the fast path's outcome is synthesize_from_state's
    with its default."""
    rng = np.random.default_rng(26 + K)
    fast = nominal_command_scalars if K == 1 else two_contact_command_scalars
    checked = 0
    for _ in range(40):
        st = _with_damping(random_state(rng, K), rng)
        p1 = st.pose.generalized(st.rho)
        p2 = p1 + 0.3 * _tangent_motion(rng, st)
        gs = tuple(g.scalars for g in st.contacts)
        units: Any = (nominal_units if K == 1 else two_contact_units)(st.damping, st.W, SPEED, PUSH)
        a1, a2 = _vec3(p1), _vec3(p2)
        try:
            ref = (tracking.synthesize_from_state(st, p2, speed=SPEED, push=PUSH, predict=False) if K == 1
                   else _general(st, p2))
        except SynthError:
            continue
        with pytest.raises(IllPosedError, match="already at the goal"):
            tracking.synthesize_from_state(st, p2, speed=SPEED, push=PUSH, beta=(1.0, 2.0), tol=0.5)
        with pytest.raises(IllPosedError, match="already at the goal"):
            fast(gs, a1, a2, (1.0, 2.0), units, tol=0.5)
        c = fast(gs, a1, a2, (1.0, 2.0), units)
        c2 = fast(gs, a1, a2, (1.0, 2.0), units, tol=0.2)
        if c is None or ref is None or ref.solver is None or ref.solver.name != NAME:
            continue
        assert c2 is not None
        _same(c, ref)
        _same(c2, ref)
        checked += 1
    assert checked >= 10
    assert math.isfinite(SPEED)


def test_fast_path_command_from_the_controller_at_a_shipped_pose_is_bit_identical_with_anisotropic_damping() -> None:
    """A shipped two-contact and one-contact problem with an anisotropic damping (largest entry on y, then on q):
    Controller.command (the fast path, deciding) is command_at(state) bit for bit."""
    from dataclasses import replace
    from pathlib import Path

    from synth import Controller, load_problem

    root = Path(__file__).resolve().parents[2]
    for name in ("peg-in-hole-two-contacts", "peg-at-chamfer", "box-on-slope-30deg"):
        pr = load_problem(root / "problems" / f"{name}.toml")
        for B in (np.array([[2.0, 0.3, 0.1], [0.3, 49.0, 0.2], [0.1, 0.2, 3.0]]),
                  np.array([[2.0, 0.3, 0.1], [0.3, 1.5, 0.2], [0.1, 0.2, 7.0]])):
            p = replace(pr, damping=B)
            ctl = Controller(p, "qp", robust=False)
            assert ctl._nominal_floats(p.start) is not None
            assert _outcome(lambda c=ctl, q=p: c.command(q.start)) == _outcome(
                lambda c=ctl, q=p: c.command_at(c.state(q.start)))
