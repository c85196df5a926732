"""The reduced two-contact margin QP (synth.commands.qp.margin2) against first principles: its algebra against a solve
of the full equality rows, its objective against the full QP's for any targets, its hand-backs on both sides of
each threshold, and its two phases against the full scenario QP and against their own KKT conditions (numpy)."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from scipy.optimize import nnls

from synth import load_problem
from synth._types import Array
from synth.certify.scenarios import perturb_state, vertex_scenarios
from synth.commands.controller import Controller
from synth.commands.qp import tracking
from synth.commands.qp.build import CommandQP, build_command_qp, force_targets, reaction_columns
from synth.commands.qp.margin2 import RCOND_MIN, ReducedMarginQP, reduced_margin_qp
from synth.errors import SolverError
from synth.geometry.state import ContactState

ROOT = Path(__file__).resolve().parents[2]
MODES = ("slide+", "slide-")
PUSH = 0.5
V_T0 = np.array([0.01, -0.49, 0.02])
Z3 = np.zeros((0, 3))
Z0 = np.zeros(0)


@lru_cache(maxsize=1)
def _peg_states() -> tuple[ContactState, ...]:
    """The peg-in-hole start and its 32 perturbed vertex scenarios (the nominal one first)."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    state = Controller(pr, "qp", robust=False).state(pr.start).with_damping_scaled(1.0)
    return tuple([state] + [perturb_state(state, sc) for sc in vertex_scenarios(pr.uncertainty, 2)[1:]])


def _tangent(v: np.ndarray) -> np.ndarray:
    """``v`` projected onto the nominal peg contacts' tangent line (``n'_k . v_t = 0``, as a desired motion is)."""
    N = np.array([g.n_prime for g in _peg_states()[0].contacts])
    return v - N.T @ np.linalg.solve(N @ N.T, N @ v)


V_T = _tangent(V_T0)


def _peg(S: int, targets: Any = None, f_min: Any = None, s_min: Any = None,
         force_weight: float = 0.1) -> tuple[list[ContactState], CommandQP, ReducedMarginQP, np.ndarray]:
    """The first ``S`` peg scenarios: the full QP (build_command_qp), the reduction and the targets used."""
    states = list(_peg_states()[:S])
    tg = force_targets(states[0], MODES, PUSH, (1.0, 2.0)) if targets is None else np.asarray(targets, dtype=float)
    fm = 0.2 * np.abs(tg) if f_min is None else np.asarray(f_min, dtype=float)
    sm = np.array([0.01, 0.02]) if s_min is None else np.asarray(s_min, dtype=float)
    full = build_command_qp(states, MODES, V_T, tg, push=PUSH, force_weight=force_weight, f_min=fm, s_min=sm)
    frames = np.stack([s.frame_rows for s in states])
    red = reduced_margin_qp(frames, states[0].W, MODES, V_T, tg, push=PUSH, force_weight=force_weight, f_min=fm,
                            s_min=sm, directions=tracking._SPHERE, solver=None)
    assert red is not None
    return states, full, red, tg


def _full_path(states: list[ContactState], full: CommandQP, tg: np.ndarray, cut_v: np.ndarray,
               cut_h: np.ndarray) -> tuple[np.ndarray | None, float | None]:
    """The full scenario QP's two phases (tracking._solve with the push budget and the cuts on v_c)."""
    Gnom, _ = reaction_columns(states[0], MODES)
    G, h = tracking._push_budget(states[0].W, Gnom, PUSH)
    cG = np.zeros((cut_v.shape[0], G.shape[1]))
    cG[:, :3] = cut_v
    su = SimpleNamespace(qp=full, targets=tg, v_t=V_T)
    x, _, margin = tracking._solve(su, np.vstack([G, cG]), np.concatenate([h, cut_h]), None, True)  # type: ignore[arg-type]
    return x, margin


def _kkt_residual(P: np.ndarray, q: np.ndarray, C: np.ndarray, b: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """``(max(C y - b), |P y + q + C_act' mu|_inf)`` with ``mu >= 0`` on the active rows fitted by NNLS, both
    relative to the problem's scale: the KKT conditions of ``min 1/2 y'Py + q'y, C y <= b`` checked with numpy."""
    sc = max(1.0, float(np.max(np.abs(q))), float(np.max(np.abs(b))), float(np.max(np.abs(y))))
    r = C @ y - b
    g = P @ y + q
    act = np.flatnonzero(r > -1e-9 * sc)
    if act.size:
        mu, _ = nnls(C[act].T, -g, maxiter=1000)
        g = g + C[act].T @ mu
    return float(np.max(r)) / sc, float(np.max(np.abs(g))) / sc


def _phase2_free_tau_qp(red: Any, Rv: Array, nr: int, nm: int) -> tuple[Array, Array]:
    """Phase 2 with a free ``t`` in ``y = (v_c, t)``: its Hessian and its rows ``(Rv | lam_ref on the margin rows)``
    plus ``-t <= -0.98 tau*``, as the module docstring poses it (weights 1e-9 on ``t`` and the regularization)."""
    C2 = np.zeros((Rv.shape[0] + 1, 4))
    C2[:-1, :3] = Rv
    C2[nr:nr + nm, 3] = red.lam_ref
    C2[-1, 3] = -1.0
    P2 = np.zeros((4, 4))
    P2[:3, :3] = red.hess_v + 1e-9 * red.reg_v
    P2[3, 3] = 1e-9
    return P2, C2


def _random_frames(rng: np.random.Generator, S: int) -> tuple[np.ndarray, np.ndarray]:
    """``S`` scenarios of two contacts ``(n', v_f, mu)`` with random unit normals, lever arms and friction, and a
    random SPD ``W``."""
    rows = []
    for _ in range(S):
        sc = []
        for _ in range(2):
            a = rng.uniform(0, 2 * math.pi)
            n = np.array([math.cos(a), math.sin(a)])
            r = rng.normal(size=2)
            rho = 0.7
            nq = n[0] * r[1] - n[1] * r[0]
            vq = n[0] * r[0] + n[1] * r[1]
            sc.append([n[0], n[1], nq / rho, n[1], -n[0], vq / rho, rng.uniform(0.0, 0.8)])
        rows.append(sc)
    A = rng.normal(size=(3, 3))
    return np.array(rows), A @ A.T + 0.3 * np.eye(3)


# --- (c) the reduction's algebra --------------------------------------------------------------------------------


def test_reduced_forces_and_motions_solve_every_scenarios_equality_rows() -> None:
    """For random frames, W and commands: ``L_s v_c`` is the force that numpy's solve of ``n'_sk . v_o^s = 0`` with
    ``v_o^s = v_c + W D_s' lam`` gives; the rows on ``v_c`` are ``-lam_sk + f_min_k`` and ``-sigma_k v_f_sk . v_o^s +
    s_min_k``, the margin rows ``-lam``, the budget ``a_i . (v_o^0 - v_c)``, the regularization ``|v|^2 +
    sum |lam^s|^2``, and ``v_c = v_t + J a`` holds the nominal motion at ``v_t`` with nominal forces ``a``."""
    rng = np.random.default_rng(3)
    sig = np.array([1.0, -1.0])
    for _ in range(20):
        S = int(rng.integers(1, 5))
        frames, W = _random_frames(rng, S)
        f_min, s_min = rng.uniform(0, 1, 2), rng.uniform(0, 1, 2)
        tg = rng.uniform(0.2, 2.0, 2)
        N0 = frames[0, :, :3]
        v_t = rng.normal(size=3)
        v_t -= N0.T @ np.linalg.lstsq(N0.T, v_t, rcond=None)[0]  # tangent to both nominal contacts
        dirs = rng.normal(size=(7, 3))
        red = reduced_margin_qp(frames, W, MODES, v_t, tg, push=PUSH, force_weight=0.1, f_min=f_min, s_min=s_min,
                                directions=dirs, solver=None)
        assert red is not None
        for v in rng.normal(size=(5, 3)):
            lams, vos = [], []
            for s in range(S):
                N, Vf, mu = frames[s, :, :3], frames[s, :, 3:6], frames[s, :, 6]
                D = N - (sig * mu)[:, None] * Vf
                lam = np.linalg.solve(N @ W @ D.T, -N @ v)
                vo = v + W @ D.T @ lam
                np.testing.assert_allclose(N @ vo, 0.0, atol=1e-9 * (1 + np.abs(v).max()))
                lams.append(lam)
                vos.append(vo)
            lam_all = np.concatenate(lams)
            sc = 1e-9 * (1 + np.abs(lam_all).max() + np.abs(v).max())
            np.testing.assert_allclose(red.full(v), np.concatenate([v, lam_all]), rtol=0, atol=sc)
            want = np.concatenate([np.concatenate([-lams[s] + f_min,
                                                   -sig * (frames[s, :, 3:6] @ vos[s]) + s_min]) for s in range(S)])
            np.testing.assert_allclose(red.rows_v @ v - red.h_v, want, rtol=0, atol=sc)
            np.testing.assert_allclose(red.margin_v @ v, -lam_all, rtol=0, atol=sc)
            np.testing.assert_allclose(red.budget_v @ v, dirs @ (vos[0] - v), rtol=0, atol=sc * 10)
            assert v @ red.reg_v @ v == pytest.approx(v @ v + lam_all @ lam_all, rel=1e-9)
        assert red.lam_ref == float(np.max(np.abs(tg)))
        for a in rng.normal(size=(3, 2)):
            vc = v_t + red.J @ a
            np.testing.assert_allclose(red.L[0] @ vc, a, rtol=0, atol=1e-9 * (1 + np.abs(a).max()))
            N, Vf, mu = frames[0, :, :3], frames[0, :, 3:6], frames[0, :, 6]
            vo = vc + W @ (N - (sig * mu)[:, None] * Vf).T @ a
            np.testing.assert_allclose(vo, v_t, rtol=0, atol=1e-9 * (1 + np.abs(vc).max()))


def test_full_point_with_tau_is_the_margin_qps_variable_vector() -> None:
    """``full(v_c, tau)`` is ``(v_c, lam^1, ..., lam^S, tau)``: the full margin QP's variables, its equality rows held
    and ``tau`` last; without ``tau`` the vector stops at the forces."""
    _, full, red, _ = _peg(3)
    for v in np.random.default_rng(4).normal(size=(5, 3)):
        x = red.full(v, 0.37)
        assert x.shape == (full.n + 1,) and x[-1] == 0.37
        np.testing.assert_array_equal(x[:-1], red.full(v))
        assert np.max(np.abs(full.A @ x[:-1] - full.b)) <= 1e-12 * max(1.0, float(np.max(np.abs(x))))


@pytest.mark.parametrize("targets", [(0.0, 0.5), (0.3, 0.0), (1.0, 2.0), (2.0, 1.0), (0.0, -0.5), (0.0, 2.5)])
def test_reduced_objective_is_the_full_qps_for_zero_unit_and_signed_targets(targets: tuple[float, float]) -> None:
    """With targets that are zero (the full QP weighs them by the largest target), exactly 1 or of either sign, the
    reduced objective at ``x = (v_c, L v_c)`` differs from build_command_qp's by a constant."""
    _, full, red, _ = _peg(3, targets=targets, f_min=np.zeros(2))
    assert np.all(np.isfinite(red.hess_v)) and np.all(np.isfinite(red.grad_v))
    diffs = []
    for v in np.random.default_rng(5).normal(size=(12, 3)):
        x = red.full(v)
        diffs.append(0.5 * x @ full.P @ x + full.q @ x - (0.5 * v @ red.hess_v @ v + red.grad_v @ v))
    assert np.ptp(diffs) <= 1e-9 * max(1.0, max(abs(d) for d in diffs))


# --- (b) the hand-backs, both sides of each threshold -----------------------------------------------------------


def _pair(W: np.ndarray, eps: float, S: int = 1) -> np.ndarray:
    """``S`` copies of two frictionless contacts with unit normals ``eps`` apart in the (x, y) plane."""
    rows = []
    for a in (0.0, eps):
        n = (math.cos(a), math.sin(a), 0.0)
        rows.append((*n, n[1], -n[0], 0.0, 0.0))
    return np.array([rows] * S)


def _reduce(frames: np.ndarray, W: np.ndarray, modes: tuple[str, ...] = MODES) -> ReducedMarginQP | None:
    z = np.zeros(2)
    return reduced_margin_qp(frames, W, modes, V_T, np.array([1.0, 1.0]), push=PUSH, force_weight=0.1, f_min=z,
                             s_min=z, directions=tracking._SPHERE, solver=None)


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_pair_matrix_threshold_is_relative_and_free_of_the_damping_scale(scale: float) -> None:
    """``|det M| / |M|_F^2`` (``M = N W D'``) is scale free: with ``W`` scaled by 1e-6 or 1e6 a pair 100x above
    RCOND_MIN is reduced and one 100x below hands back (None), as at scale 1."""
    W = scale * np.eye(3)
    poor = math.sqrt(100 * RCOND_MIN * 4)  # ratio ~ eps^2 / 4
    bad = math.sqrt(0.01 * RCOND_MIN * 4)
    assert _reduce(_pair(W, poor), W) is not None
    assert _reduce(_pair(W, bad), W) is None


def test_pair_matrix_threshold_holds_per_scenario() -> None:
    """Each scenario's pair is judged on its own: two scenarios each 1.5x above RCOND_MIN are reduced; one of them
    0.5x (below) makes the whole reduction hand back."""
    W = np.eye(3)
    ok = math.sqrt(1.5 * RCOND_MIN * 4)  # |det| / |M|_F^2 = sin^2 / (2 + 2 cos^2) ~ eps^2 / 4
    low = math.sqrt(0.5 * RCOND_MIN * 4)
    assert _reduce(_pair(W, ok, 2), W) is not None
    assert _reduce(np.concatenate([_pair(W, ok), _pair(W, low)]), W) is None
    assert _reduce(np.concatenate([_pair(W, low), _pair(W, ok)]), W) is None


def test_pair_matrix_exactly_at_the_threshold_is_not_above_it() -> None:
    """``M = diag(1, 1e-8)`` exactly (``|M|_F^2`` rounds to 1): the ratio equals RCOND_MIN and the strict test
    refuses it (None); ``diag(1, 1.01e-8)`` is above it and is reduced."""
    n = np.array([[(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0), (0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0)]])
    assert RCOND_MIN == 1e-8
    assert _reduce(n, np.diag([1.0, 1e-8, 1.0])) is None
    assert _reduce(n, np.diag([1.0, 1.01e-8, 1.0])) is not None


def test_reduction_needs_two_contacts_in_both_the_modes_and_the_frames() -> None:
    """One desired mode with two contacts' frames, two modes with one or three contacts' frames: None; two and two:
    reduced."""
    frames = np.stack([s.frame_rows for s in _peg_states()[:2]])
    W = _peg_states()[0].W
    assert _reduce(frames, W) is not None
    assert _reduce(frames, W, ("slide+",)) is None
    assert _reduce(frames, W, ("slide+", "slide-", "slide+")) is None
    assert _reduce(frames[:, :1], W) is None
    assert _reduce(np.concatenate([frames, frames[:, :1]], axis=1), W) is None


# --- (a) the two phases against the full QP and their own KKT conditions ----------------------------------------


@pytest.mark.parametrize("S, force_weight", [(33, 0.1), (1, 0.1), (1, 1e-6), (5, 1e-6)])
def test_both_phases_are_kkt_points_of_the_reduced_qp_and_the_full_qps_command(S: int, force_weight: float) -> None:
    """The reduced solve decides (a command); phase 2's command is the optimum of ``1/2 v'(H + 1e-9 R)v + g'v`` on
    the rows with ``lam >= 0.98 tau* lam_ref`` by its KKT conditions checked with numpy (1e-11); the full scenario QP
    gives the same margin ``lam_ref tau*`` (1e-7) and command (1e-6)."""
    states, full, red, tg = _peg(S, force_weight=force_weight)
    x, _, margin = red.solve(Z3, Z0)
    assert x is not None and margin is not None and margin > 0
    v = x[:3]
    np.testing.assert_array_equal(x, red.full(v))
    tau = margin / red.lam_ref
    Rv, h, nr, nm = red.rows(Z3, Z0)
    h2 = h.copy()
    h2[nr:nr + nm] = -0.98 * tau * red.lam_ref
    pr, dr = _kkt_residual(red.hess_v + 1e-9 * red.reg_v, red.grad_v, Rv, h2, v)
    assert pr <= 1e-11 and dr <= 1e-11, (pr, dr)
    xf, mf = _full_path(states, full, tg, Z3, Z0)
    assert xf is not None and mf is not None
    assert abs(margin - mf) <= 1e-7 * red.lam_ref
    np.testing.assert_allclose(x[:3], xf[:3], rtol=0, atol=1e-6 * float(np.max(np.abs(xf[:3]))))


def test_a_cut_that_empties_a_nominal_force_takes_the_free_tau_phase_and_matches_the_full_qp() -> None:
    """A cut ``lam_00 <= 0`` with a zero floor leaves no positive margin (``tau* <= 0``, to rounding): phase 2 with
    ``tau`` a variable gives the full QP's command (1e-7), that force at zero, and is its own QP's KKT point."""
    states, full, red, tg = _peg(1, f_min=np.zeros(2), s_min=np.zeros(2))
    cut_v, cut_h = red.L[0, 0:1].copy(), np.zeros(1)
    x, _, margin = red.solve(cut_v, cut_h)
    assert x is not None and margin is not None
    assert margin <= 1e-9 * red.lam_ref
    tau = margin / red.lam_ref
    assert not tau > 0.0  # the free-tau branch
    v = x[:3]
    np.testing.assert_array_equal(x, red.full(v))
    assert abs(float(red.L[0, 0] @ v)) <= 1e-9 * red.lam_ref
    xf, mf = _full_path(states, full, tg, cut_v, cut_h)
    assert xf is not None and mf is not None and abs(mf - margin) <= 1e-9 * red.lam_ref
    np.testing.assert_allclose(x, xf, rtol=0, atol=1e-7 * float(np.max(np.abs(xf))))
    # phase 2 in y = (v_c, t) with t >= 0.98 tau*: (v, max(0.98 tau*, 0)) satisfies its KKT conditions
    Rv, h, nr, nm = red.rows(cut_v, cut_h)
    P2, C2 = _phase2_free_tau_qp(red, Rv, nr, nm)
    best = min((_kkt_residual(P2, np.concatenate([red.grad_v, [0.0]]), C2, np.concatenate([h, [-0.98 * tau]]),
                              np.concatenate([v, [t]])) for t in (0.98 * tau, 0.0, tau)), key=lambda r: max(r))
    assert max(best) <= 1e-9, best


def test_a_negative_margin_is_reported_as_the_full_qp_reports_it() -> None:
    """With a floor below zero and a cut forcing ``lam_00 <= 0`` phase 1's margin (the nominal motion held at
    ``v_t``) is negative, ``tau* < 0``: the reduction reports the full QP's margin ``lam_ref tau*`` (1e-7) and the
    same phase-2 outcome (both a command, the same to 1e-6, or both none)."""
    states, full, red, tg = _peg(33, f_min=np.array([-1.0, 0.0]), s_min=np.zeros(2))
    cut_v, cut_h = red.L[0, 0:1].copy(), np.zeros(1)
    x, _, margin = red.solve(cut_v, cut_h)
    xf, mf = _full_path(states, full, tg, cut_v, cut_h)
    assert margin is not None and mf is not None and margin < -1e-3 * red.lam_ref
    assert abs(margin - mf) <= 1e-7 * red.lam_ref
    assert (x is None) == (xf is None)
    if x is not None and xf is not None:
        np.testing.assert_allclose(x[:3], xf[:3], rtol=0, atol=1e-6 * float(np.max(np.abs(xf[:3]))))


# --- the reduced solve's acceptance test ------------------------------------------------------------------------


def _vertex_qp(sign: float, big: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``min 1/2 |y|^2 + q'y`` on three independent rows ``C y <= b``, all active at a vertex ``y*`` with positive
    multipliers (so ``y*`` is the optimum): with ``big = "q"`` the gradient is ~1e12 of one sign (multipliers ~1e12),
    with ``big = "rows"`` the rows and ``b`` are ~1e12, ``b`` of one sign. Returns ``(P, q, C, b, y*)``."""
    c = 1e12 * math.pi
    lam = np.array([0.7, 1.1, 0.4])
    C = np.array([[1.0, 0.2, -0.3], [0.1, 1.0, 0.4], [0.3, 0.5, 1.0]])
    if big == "q":
        ys = np.array([0.3, -0.7, 0.45])
        u = sign * np.array([0.9, 1.3, 1.7])
        C[2] = (-u - C[:2].T @ lam[:2]) / lam[2]  # C' lam = -u: -(y* + c u) = C' (c lam - C'^-1 y*)
        return np.eye(3), c * u, C, C @ ys, ys
    ys = np.array([0.5, 0.5, 0.5])  # C y* > 0 row by row: b = sign c C y* has one sign
    Cb = sign * c * C
    return np.eye(3), -ys - sign * C.T @ lam, Cb, Cb @ ys, ys  # -(y* + q) = Cb' (lam / c)


@pytest.mark.parametrize("sign, big", [(1.0, "q"), (-1.0, "q"), (1.0, "rows"), (-1.0, "rows")])
def test_reduced_solve_accepts_an_exact_vertex_at_any_scale_of_gradient_or_rows(sign: float, big: str) -> None:
    """A QP whose optimum is a known vertex, with its gradient or its rows ~1e12 (of one sign), is solved to that
    vertex and accepted: the KKT check is relative to the problem's scale ``max |q|, |b|``, not to ``|y|``."""
    _, _, red, _ = _peg(1)
    P, q, C, b, ys = _vertex_qp(sign, big)
    y, info = red._solve(P, q, C, b)
    assert y is not None and info.status == "optimal"
    np.testing.assert_allclose(y, ys, rtol=0, atol=1e-9)


def test_reduced_solve_refuses_an_answer_that_violates_its_rows() -> None:
    """Whatever daqp returns for a nearly singular Hessian (``1e-11 I``) on the box ``|y_i| <= 1``, the reduced
    solve returns a point inside the box to its tolerance (1e-6 x scale) or raises SolverError with the reduced QP
    attached; a Hessian that is not positive definite raises SolverError, the problem attached."""
    _, _, red, _ = _peg(1)
    box = np.vstack([np.eye(3), -np.eye(3)])
    q = np.array([3.0, 3.3, 3.9])
    for e in (1e-11, 1e-10, 1e-9):
        try:
            y, _ = red._solve(e * np.eye(3), q, box, np.ones(6))
        except SolverError as exc:
            assert exc.problem is red
            continue
        assert y is not None and float(np.max(np.abs(y))) - 1.0 <= 1e-6 * 3.9
    with pytest.raises(SolverError) as err:
        red._solve(-np.eye(3), q, box, np.ones(6))
    assert err.value.problem is red


def test_free_tau_phase_on_rows_where_tau_is_positive_is_the_substituted_phase() -> None:
    """Where ``tau* > 0`` the general phase 2 (``tau`` a variable, ``tau >= 0.98 tau*``) and the substituted one
    have the same command (1e-9) with ``tau`` at its bound; both are KKT points of the general form (numpy)."""
    _, _, red, _ = _peg(1, force_weight=1e-6)
    x, _, margin = red.solve(Z3, Z0)
    assert x is not None and margin is not None and margin > 0
    tau = margin / red.lam_ref
    Rv, h, nr, nm = red.rows(Z3, Z0)
    y, _ = red._phase2_free_tau(Rv, h, nr, nm, tau)
    assert y is not None
    np.testing.assert_allclose(y[:3], x[:3], rtol=0, atol=1e-9 * float(np.max(np.abs(x[:3]))))
    assert abs(y[3] - 0.98 * tau) <= 1e-9 * tau
    P2, C2 = _phase2_free_tau_qp(red, Rv, nr, nm)
    pr, dr = _kkt_residual(P2, np.concatenate([red.grad_v, [0.0]]), C2, np.concatenate([h, [-0.98 * tau]]), y)
    assert pr <= 1e-11 and dr <= 1e-11, (pr, dr)


def test_reduction_of_random_two_contact_states_decides_and_is_a_kkt_point() -> None:
    """On random two-contact states (test_margin_reduced's generator) with two sliding modes and a robust set, the
    reduction applies and its command is a KKT point (numpy, 1e-10) of its phase 2."""
    from tests.commands.test_margin_reduced import _case

    rng = np.random.default_rng(7)
    done = 0
    for _ in range(12):
        state, p2, kw, unc = _case(rng)
        b, v = tracking._units(state, kw["speed"], kw["push"])
        st = state.with_damping_scaled(1.0 / b)
        try:
            su = tracking._setup(st, p2, kw["speed"] / v, kw["push"] / v, kw["beta"], unc, 0.1, 0.2, 0.2, 1e-12,
                                 build=False)
        except Exception:
            continue
        if "stick" in su.modes or len(su.scenarios) == 1:
            continue
        red = tracking._reduced(su, tracking._floats(su), kw["push"] / v, 0.1, None)
        assert red is not None
        try:
            x, _, margin = red.solve(Z3, Z0)
        except SolverError:
            continue
        if x is None or margin is None or margin <= 0:
            continue
        Rv, h, nr, nm = red.rows(Z3, Z0)
        h2 = h.copy()
        h2[nr:nr + nm] = -0.98 * margin
        pr, dr = _kkt_residual(red.hess_v + 1e-9 * red.reg_v, red.grad_v, Rv, h2, x[:3])
        assert pr <= 1e-10 and dr <= 1e-10, (pr, dr)
        done += 1
    assert done >= 4


def test_replacing_the_reduced_objective_changes_the_command() -> None:
    """Sanity of the KKT check above: the same rows with the tracking objective of another desired motion give a
    command that is not a KKT point of the first (so the check can tell optima apart)."""
    _, _, red, _ = _peg(3)
    x, _, margin = red.solve(Z3, Z0)
    assert x is not None and margin is not None
    other = replace(red, grad_v=red.grad_v + 0.3)
    y, _, _ = other.solve(Z3, Z0)
    assert y is not None
    Rv, h, nr, nm = red.rows(Z3, Z0)
    h2 = h.copy()
    h2[nr:nr + nm] = -0.98 * margin
    assert max(_kkt_residual(red.hess_v + 1e-9 * red.reg_v, red.grad_v, Rv, h2, y[:3])) > 1e-6
