"""The command QP as data (synth.commands.qp.build), checked against hand geometry: a corner and a face of a box on
a table with a coupled damping B, whose n' and v_f are written down from the contact points; optima of one-scenario
QPs solved by hand; the robust QP's objective and rows over scenarios whose perturbed normals and frictions are
computed here; the target split against its defining properties; the press checks on both sides of their
thresholds; daqp's bounds and row types."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from synth import IllPosedError, make_problem
from synth.certify.scenarios import Scenario, perturb_state
from synth.commands.qp import build
from synth.commands.qp.backends import solve_qp
from synth.commands.qp.build import (
    CommandQP,
    bounds_and_sense,
    build_command_qp,
    check_pair_presses,
    check_presses,
    force_columns,
    force_targets,
    reaction_columns,
    target_split,
)
from synth.commands.qp.nominal import build_nominal_qp
from synth.commands.result import PRESS_TOL
from synth.geometry.state import ContactState, contact_state

# A coupled SPD damping (every entry of B and of B^-1 nonzero), so that no component of a reaction decouples.
B = np.array([[2.0, 0.3, -0.2], [0.3, 1.5, 0.4], [-0.2, 0.4, 1.2]])
W = np.linalg.inv(B)
RHO = 0.5

# The 1 x 0.5 box on the table y <= 0, reference point at its centre (0, 0.25), rho = 0.5. Its corner
# (-0.5, -0.25) touches at c = (-0.5, 0): r = (0.5, 0.25), n = (0, 1), n_q = n_x r_y - n_y r_x = -0.5,
# v_q = n_x r_x + n_y r_y = 0.25, so n' = (0, 1, -1) and v_f = (1, 0, 0.5). The other corner (0.5, -0.25):
# r = (-0.5, 0.25), n' = (0, 1, 1), v_f = (1, 0, 0.5).
NP0, VF0 = np.array([0.0, 1.0, -1.0]), np.array([1.0, 0.0, 0.5])
NP1, VF1 = np.array([0.0, 1.0, 1.0]), np.array([1.0, 0.0, 0.5])


def _box(mu: float, corners: tuple[int, ...]) -> ContactState:
    pr = make_problem({
        "mu": mu, "rho": RHO, "damping": B.tolist(),
        "mobile": {"vertices": [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]},
        "fixed": [{"vertices": [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]}],
        "start": {"x": 0.0, "y": 0.25, "phi": 0.0}, "goal": {"x": 1.0, "y": 0.25, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": v, "fixed": 0, "fixed_edge": 2} for v in corners]})
    return contact_state(pr)


@pytest.fixture(autouse=True)
def fresh_senses(monkeypatch: pytest.MonkeyPatch) -> None:
    """An empty cache of daqp bounds and row types, so that every QP built here computes its own."""
    monkeypatch.setattr(build, "_SENSES", {})


def _corner_geometry(theta: float = 0.0, delta: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The n' and v_f of the first corner with its normal rotated by theta and its contact point moved by delta along
    the nominal tangent (1, 0): n = (-sin theta, cos theta), r = (0.5 - delta, 0.25)."""
    nx, ny = -math.sin(theta), math.cos(theta)
    rx, ry = 0.5 - delta, 0.25
    return np.array([nx, ny, (nx * ry - ny * rx) / RHO]), np.array([ny, -nx, (nx * rx + ny * ry) / RHO])


# ---------------------------------------------------------------------------------------------------------------
# daqp's form: bounds and row types


@pytest.mark.parametrize(("mi", "me"), [(3, 1), (5, 2), (0, 2), (4, 0)])
def test_bounds_and_senses_are_daqps_inequality_then_equality_form(mi: int, me: int) -> None:
    """The lower bounds are -1e30 (none) on the mi inequality rows and b = 0 on the me equality rows; the row types are
    0 (inequality) then 5 (equality), as C ints (what daqp's buffers take)."""
    bl, sense = bounds_and_sense(mi, me)
    assert bl.dtype == np.float64 and bl.tolist() == [-1e30] * mi + [0.0] * me
    assert sense.dtype == np.intc and sense.tolist() == [0] * mi + [5] * me


def test_bounds_and_senses_are_shared_between_qps_of_one_shape() -> None:
    """As documented, QPs of one shape share their bound and sense arrays (daqp does not write them)."""
    a = bounds_and_sense(6, 3)
    b = bounds_and_sense(6, 3)
    assert a[0] is b[0] and a[1] is b[1]
    assert bounds_and_sense(6, 2)[0].shape == (8,)


def test_stacked_form_of_a_built_qp_is_g_then_a_with_their_bounds() -> None:
    """The built QP's stacked form is C = [G; A], bu = [h; b], bl = [-1e30; b] with row types 0 then 5."""
    st = _box(0.3, (0, 1))
    modes = ("stick", "slide+")
    qp = build_command_qp([st], modes, np.array([1.0, 0.0, 0.0]), force_targets(st, modes, 0.5, (1.0, 0.6)),
                          push=0.5, f_min=np.array([0.1, 0.2]), s_min=np.array([0.0, 0.3]))
    C, bu, bl, sense = qp.stacked
    mi, me = qp.G.shape[0], qp.A.shape[0]
    assert (mi, me) == (2 + 1 + 2, 2 + 1)  # lam_n per contact, the sliding one's sense, two cone rows; n' twice, v_f
    assert np.array_equal(C, np.vstack((qp.G, qp.A))) and np.array_equal(bu, np.concatenate((qp.h, qp.b)))
    assert bl.tolist() == [-1e30] * mi + [0.0] * me and not qp.b.any()
    assert sense.dtype == np.intc and sense.tolist() == [0] * mi + [5] * me


# ---------------------------------------------------------------------------------------------------------------
# one scenario: the optimum by hand


def _hand_optimum(v_t: np.ndarray, sigma: int, f_min: float, s_min: float, lam_star: float) -> tuple[np.ndarray, float]:
    """The one-contact QP's optimum in (v_o, lam), where it separates: v_o is the point of {n'.v = 0,
    sigma v_f.v >= s_min} nearest v_t, and lam = max(lam*, f_min)."""
    v_o = v_t - (NP0 @ v_t) / (NP0 @ NP0) * NP0
    if sigma * (VF0 @ v_o) < s_min:  # the sliding row is active: project onto n'.v = 0, v_f.v = sigma s_min
        M = np.array([[NP0 @ NP0, NP0 @ VF0], [VF0 @ NP0, VF0 @ VF0]])
        a = np.linalg.solve(M, np.array([NP0 @ v_t, VF0 @ v_t - sigma * s_min]))
        v_o = v_t - a[0] * NP0 - a[1] * VF0
    return v_o, max(lam_star, f_min)


@pytest.mark.parametrize(("mode", "v_t", "f_min", "s_min"), [
    ("slide+", (1.0, 0.0, 0.0), 0.0, 0.0),     # v_t on the C-face: tracked exactly, the target force
    ("slide+", (1.0, 0.4, 0.0), 3.0, 0.0),     # off the C-face, and a minimum normal force above the target
    ("slide+", (1.0, 0.4, 0.0), 0.0, 1.5),     # a minimum sliding speed above the projection's
    ("slide-", (-0.8, 0.3, 0.2), 0.0, 1.0),     # the same backwards
])
def test_one_contact_optimum_is_the_projection_of_v_t_with_the_clipped_target_force(
        mode: str, v_t: tuple[float, float, float], f_min: float, s_min: float) -> None:
    """The daqp solution of the one-corner QP is the hand optimum: v_o the nearest velocity to v_t that keeps the
    contact and slides in the intended sense at s_min or faster, lam = max(lam*, f_min) with lam* = push / |B^-1 d|
    (d = n' - sigma mu v_f), and the command v_c = v_o - B^-1 d lam."""
    mu, push = 0.3, 0.5
    sigma = 1 if mode == "slide+" else -1
    st = _box(mu, (0,))
    vt = np.array(v_t)
    d = NP0 - sigma * mu * VF0
    lam_star = push / float(np.linalg.norm(W @ d))
    tg = force_targets(st, (mode,), push, (1.0,))
    assert tg.tolist() == pytest.approx([lam_star], rel=1e-12)
    qp = build_command_qp([st], (mode,), vt, tg, push=push, f_min=np.array([f_min]), s_min=np.array([s_min]))
    assert qp.targets.tolist() == tg.tolist()
    x, info = solve_qp(qp)
    assert x is not None and info.status == "optimal"
    v_o, lam = _hand_optimum(vt, sigma, f_min, s_min, lam_star)
    v_c = qp.command(x)
    assert v_c.shape == (3,)
    assert np.allclose(v_c, v_o - W @ d * lam, atol=1e-9)
    assert np.allclose(x[3:], [lam], atol=1e-9)
    assert np.allclose(qp.velocity_maps[0] @ x, v_o, atol=1e-9)
    assert abs(NP0 @ v_o) <= 1e-12 and sigma * (VF0 @ v_o) >= s_min - 1e-12


def test_nominal_qps_command_is_the_damping_balance() -> None:
    """In the nominal QP's coordinates y = (v_o, lam), command(y) is the v_c of B (v_c - v_o) + d lam = 0."""
    st = _box(0.3, (0,))
    tg = force_targets(st, ("slide+",), 0.5, (1.0,))
    qp = build_nominal_qp(st, ("slide+",), np.array([1.0, 0.0, 0.0]), tg, push=0.5)
    d = NP0 - 0.3 * VF0
    rng = np.random.default_rng(3)
    for _ in range(3):
        y = rng.normal(size=4)
        v_c = qp.command(y)
        assert v_c.shape == (3,)
        assert np.allclose(B @ (v_c - y[:3]) + d * y[3], 0.0, atol=1e-12)


# ---------------------------------------------------------------------------------------------------------------
# the scale of the KKT check


@pytest.mark.parametrize(("v_t", "f_min", "s_min", "biggest"), [
    ((-4.0, 0.0, 0.0), 0.0, 0.0, "q+"),     # q_vc = -2 v_t: its largest entry is +8
    ((4.0, 0.0, 0.0), 0.0, 0.0, "q-"),      # ... -8
    ((0.1, 0.0, 0.0), 40.0, 0.0, "h-"),     # h = -f_min = -40 on the normal-force row
    ((0.1, 0.0, 0.0), 0.0, -40.0, "h+"),    # a negative minimum sliding speed (backwards by up to 40): h = +40
])
def test_scale_is_the_larger_infinity_norm_of_q_and_h(v_t: tuple[float, float, float], f_min: float, s_min: float,
                                                      biggest: str) -> None:
    """The KKT check's scale is max(|q|_inf, |h|_inf) (CommandQP.scale), whichever of q and h and of their signs
    holds the largest magnitude; q and h by hand: with V = [I | B^-1 d], q = -2 (v_t, (B^-1 d) . v_t + c lam*)
    (c lam* = w_f push^2 / lam*), h = (-f_min, -s_min)."""
    push, wf = 0.05, 0.1
    st = _box(0.3, (0,))
    vt = np.array(v_t)
    Wd = W @ (NP0 - 0.3 * VF0)
    lam_star = push / float(np.linalg.norm(Wd))
    qp = build_command_qp([st], ("slide+",), vt, np.array([lam_star]), push=push, force_weight=wf,
                          f_min=np.array([f_min]), s_min=np.array([s_min]))
    q = np.concatenate((-2.0 * vt, [-2.0 * (Wd @ vt + wf * push**2 / lam_star)]))
    h = np.array([-f_min, -s_min])
    assert np.allclose(qp.q, q, rtol=1e-12, atol=1e-15) and sorted(qp.h.tolist()) == sorted(h.tolist())
    both = np.concatenate((q, h))
    i = int(np.argmax(abs(both)))
    assert biggest == ("q" if i < 4 else "h") + ("+" if both[i] > 0 else "-")  # the case meant
    assert qp.scale == pytest.approx(float(abs(both).max()), rel=1e-12)


# ---------------------------------------------------------------------------------------------------------------
# the robust QP over scenarios


SCENARIOS = [Scenario(None, (0.0, 0.0), (0.0, 0.0)), Scenario(0.6, (0.0, 0.0), (0.0, 0.0)),
             Scenario(None, (0.05, 0.0), (0.02, 0.0))]


def _scenario_frames(sc: Scenario, mu: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(n', v_f, mu) of the face's two corners in scenario sc, by hand (only the first corner is rotated/moved)."""
    np0, vf0 = _corner_geometry(sc.theta[0], sc.delta[0])
    m = mu if sc.mu is None else sc.mu
    assert sc.theta[1] == 0.0 and sc.delta[1] == 0.0
    return [(np0, vf0, m), (NP1, VF1, m)]


def _robust(weights: np.ndarray | None) -> tuple[CommandQP, dict[str, Any]]:
    mu, push, wf = 0.3, 0.7, 0.3
    st = _box(mu, (0, 1))
    modes = ("stick", "slide+")
    v_t = np.array([1.0, 0.1, -0.2])
    tg = force_targets(st, modes, push, (1.0, 0.6))
    f_min, s_min = np.array([0.15, 0.25]), np.array([0.0, 0.35])
    states = [st] + [perturb_state(st, sc) for sc in SCENARIOS[1:]]
    qp = build_command_qp(states, modes, v_t, tg, push=push, force_weight=wf, f_min=f_min, s_min=s_min,
                          weights=weights)
    return qp, {"mu": mu, "push": push, "wf": wf, "v_t": v_t, "tg": tg, "f_min": f_min, "s_min": s_min}


def _predicted(x: np.ndarray, s: int, frames: list[tuple[np.ndarray, np.ndarray, float]]) -> tuple[np.ndarray,
                                                                                                      np.ndarray]:
    """v_o^s = v_c + B^-1 (lam_n0 n'_0 + lam_t0 v_f_0 + lam_n1 (n'_1 - mu v_f_1)) for the stick / slide+ face,
    and scenario s's forces, from x = (v_c, lam^0, lam^1, ...) with three forces per scenario."""
    lam = x[3 + 3 * s: 6 + 3 * s]
    (n0, f0, _), (n1, f1, m1) = frames
    return x[:3] + W @ (lam[0] * n0 + lam[1] * f0 + lam[2] * (n1 - m1 * f1)), lam


@pytest.mark.parametrize("weights", [None, np.array([2.0, 0.5, 1.25])])
def test_robust_objective_is_the_weighted_sum_of_each_scenarios_tracking_and_force_error(
        weights: np.ndarray | None) -> None:
    """For random x: 1/2 x'Px + q'x + const = sum_s w_s (|v_o^s - v_t|^2 + sum_j c_j (lam^s_j - lam*_j)^2), with
    v_o^s from each scenario's own reaction columns, c_j = w_f push^2 / lam*_j^2 (w_f push^2 / max|lam*|^2 for the
    sticking contact's zero tangential target) and w_s = 1 by default."""
    qp, p = _robust(weights)
    tg = p["tg"]
    assert tg[1] == 0.0 and qp.n == 3 + 3 * 3
    w = np.ones(3) if weights is None else weights
    c = p["wf"] * p["push"] ** 2 / np.where(tg != 0, tg, abs(tg).max()) ** 2
    rng = np.random.default_rng(11)
    for _ in range(3):
        x = rng.normal(size=qp.n)
        obj, const = 0.0, 0.0
        for s, sc in enumerate(SCENARIOS):
            v_o, lam = _predicted(x, s, _scenario_frames(sc, p["mu"]))
            assert np.allclose(qp.velocity_maps[s] @ x, v_o, atol=1e-12)
            obj += w[s] * (float((v_o - p["v_t"]) @ (v_o - p["v_t"])) + float(c @ (lam - tg) ** 2))
            const += w[s] * (float(p["v_t"] @ p["v_t"]) + float(c @ tg**2))
        assert 0.5 * x @ qp.P @ x + qp.q @ x + const == pytest.approx(obj, rel=1e-10, abs=1e-10)


def test_robust_rows_keep_every_contact_in_every_scenario_with_its_own_cone() -> None:
    """The rows in each scenario s (perturbed normal, point and friction): n'_k . v_o^s = 0 for both corners and
    v_f_0 . v_o^s = 0 for the sticking one; lam_n >= f_min, v_f_1 . v_o^s >= s_min for the sliding one and
    |lam_t| <= mu_s lam_n with that scenario's mu_s."""
    qp, p = _robust(None)
    assert [(c.s, c.k, c.kind, c.index) for c in qp.columns] == [
        (s, k, kind, 3 + 3 * s + j) for s in range(3) for j, (k, kind) in enumerate([(0, "n"), (0, "t"), (1, "n")])]
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = rng.normal(size=qp.n)
        eq, ineq = [], []
        for s, sc in enumerate(SCENARIOS):
            frames = _scenario_frames(sc, p["mu"])
            v_o, lam = _predicted(x, s, frames)
            (n0, f0, m0), (n1, f1, _) = frames
            eq += [n0 @ v_o, f0 @ v_o, n1 @ v_o]
            ineq += [p["f_min"][0] - lam[0], p["f_min"][1] - lam[2], p["s_min"][1] - f1 @ v_o,
                     lam[1] - m0 * lam[0], -lam[1] - m0 * lam[0]]
        assert np.allclose(np.sort(qp.A @ x - qp.b), np.sort(eq), atol=1e-12)
        assert np.allclose(np.sort(qp.G @ x - qp.h), np.sort(ineq), atol=1e-12)


def test_a_force_on_a_scenarios_cone_edge_satisfies_only_that_scenarios_cone_rows() -> None:
    """Friction at mu = 0.6 (scenario 1's coefficient) is on scenario 1's cone edge (row = 0) and outside the
    nominal cone mu = 0.3 (row > 0): the cone rows of each scenario carry its own friction coefficient."""
    qp, _ = _robust(None)
    x = np.zeros(qp.n)
    for s in range(3):
        x[3 + 3 * s: 6 + 3 * s] = (1.0, 0.6, 1.0)  # lam_n0 = 1, lam_t0 = 0.6, lam_n1 = 1
    r = qp.G @ x - qp.h
    # the cone rows of scenario s: no v_c term (forces only) and a term in its lam_t (x[4 + 3 s])
    force_only = [i for i in range(qp.G.shape[0]) if not qp.G[i, :3].any()]
    by_scenario = {s: sorted(float(r[i]) for i in force_only if qp.G[i, 4 + 3 * s] != 0.0) for s in range(3)}
    assert by_scenario[0] == pytest.approx([-0.9, 0.3], abs=1e-12)   # 0.6 - 0.3 > 0: outside the nominal cone
    assert by_scenario[1] == pytest.approx([-1.2, 0.0], abs=1e-12)   # on scenario 1's edge
    assert by_scenario[2] == pytest.approx([-0.9, 0.3], abs=1e-12)


def test_a_zero_target_is_weighted_by_the_largest_target_magnitude() -> None:
    """With targets of both signs, the zero target's force term is w_f push^2 (lam - 0)^2 / max_j |lam*_j|^2, the
    largest magnitude here being a (negative) friction target inside its cone (mu = 2)."""
    st = _box(2.0, (0, 1))
    tg = np.array([1.0, -1.5, 0.8, 0.0])  # contact 0: lam_n 1, lam_t -1.5 (|lam_t| <= 2 lam_n); contact 1: 0.8, 0
    v_t = np.array([0.5, 0.0, 0.0])
    push, wf = 0.4, 0.2
    qp = build_command_qp([st], ("stick", "stick"), v_t, tg, push=push, force_weight=wf)
    c = wf * push**2 / np.array([1.0, 1.5, 0.8, 1.5]) ** 2
    rng = np.random.default_rng(2)
    for _ in range(3):
        x = rng.normal(size=qp.n)
        lam = x[3:]
        v_o = x[:3] + W @ (lam[0] * NP0 + lam[1] * VF0 + lam[2] * NP1 + lam[3] * VF1)
        obj = 2.0 * (float((v_o - v_t) @ (v_o - v_t)) + float(c @ (lam - tg) ** 2))
        const = 2.0 * (float(v_t @ v_t) + float(c @ tg**2))
        assert 0.5 * x @ qp.P @ x + qp.q @ x + 0.5 * const == pytest.approx(0.5 * obj, rel=1e-10, abs=1e-10)


# ---------------------------------------------------------------------------------------------------------------
# targets and reaction columns


DS = [(0.3, 1.1, -0.7), (-0.8, 0.9, 0.55)]


@pytest.mark.parametrize(("ds", "beta"), [(DS, (1.0, 0.6)), (DS[:1], (1.0,)), ([DS[1]], (1.0,))])
def test_target_reaction_is_along_the_weighted_unit_edges_with_the_push_as_its_motion(
        ds: list[tuple[float, float, float]], beta: tuple[float, ...]) -> None:
    """g* = sum_k lam*_k d_k points along sum_k beta_k d_k / |d_k|, its motion |B^-1 g*| is the push, and the split
    is lam*_k proportional to beta_k / |d_k|, for a coupled B^-1 (every entry and every component nonzero)."""
    push = 0.7
    dn = [math.sqrt(sum(c * c for c in d)) for d in ds]
    meta = [(k, "n") for k in range(len(ds))]
    lam = target_split(ds, dn, tuple(tuple(r) for r in W.tolist()), push, beta, meta)
    D = np.array(ds).T
    g = D @ np.array(lam)
    u = D @ (np.array(beta) / np.array(dn))
    assert abs(float(np.linalg.norm(W @ g)) - push) <= 1e-12 * push
    assert float(g @ u) == pytest.approx(float(np.linalg.norm(g) * np.linalg.norm(u)), rel=1e-12)
    ratios = [lam[k] * dn[k] / beta[k] for k in range(len(ds))]
    assert ratios == pytest.approx([ratios[0]] * len(ds), rel=1e-12)


@pytest.mark.parametrize("d", [(1.0, 0.0, 0.4), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)])
def test_target_of_an_edge_with_zero_components_is_push_over_its_motion(d: tuple[float, float, float]) -> None:
    """Edges with zero y or q components (a sticking wall contact, n' = (1, 0, n_q); a table contact whose normal
    passes through the reference point, n' = (0, 1, 0); both): one contact's target is lam* = push / |B^-1 d|,
    and its tangential target 0."""
    push = 0.7
    lam = target_split([d], [math.sqrt(sum(c * c for c in d))], tuple(tuple(r) for r in W.tolist()), push, (1.0,),
                       [(0, "n"), (0, "t")])
    assert lam == pytest.approx([push / float(np.linalg.norm(W @ np.array(d))), 0.0], rel=1e-12)


def test_sticking_contacts_aim_at_their_normal_with_zero_friction_target() -> None:
    """A sticking corner's targets are (lam_n*, 0) with n' in place of the cone edge; the sliding corner's
    d = n' - mu v_f; together g* = lam_n0* n'_0 + lam_n1* d_1 has |B^-1 g*| = push and the split ~ beta_k / |d_k|."""
    st = _box(0.3, (0, 1))
    beta = (1.0, 0.6)
    tg = force_targets(st, ("stick", "slide+"), 0.5, beta)
    assert len(tg) == 3 and tg[1] == 0.0 and tg[0] > 0 and tg[2] > 0
    d = [NP0, NP1 - 0.3 * VF1]
    g = tg[0] * d[0] + tg[2] * d[1]
    assert float(np.linalg.norm(W @ g)) == pytest.approx(0.5, rel=1e-12)
    assert tg[0] * np.linalg.norm(d[0]) / beta[0] == pytest.approx(tg[2] * np.linalg.norm(d[1]) / beta[1], rel=1e-12)
    tg2 = force_targets(st, ("stick", "stick"), 0.5, beta)
    assert tg2[1] == 0.0 and tg2[3] == 0.0


def test_force_columns_are_a_normal_per_contact_then_a_tangential_per_sticking_one() -> None:
    """(contact, kind) per force variable: "n" for every contact, followed by "t" when it sticks."""
    assert force_columns(("stick", "slide+", "slide-", "stick")) == [
        (0, "n"), (0, "t"), (1, "n"), (2, "n"), (3, "n"), (3, "t")]
    assert force_columns(("slide-",)) == [(0, "n")]


def test_reaction_columns_are_the_cone_edges_and_the_sticking_frame() -> None:
    """Sliding with sense sigma: n' - sigma mu v_f; sticking: n' and v_f; and modes that do not name every
    contact are refused instead of silently dropping a contact's force."""
    st = _box(0.3, (0, 1))
    G, meta = reaction_columns(st, ("stick", "slide-"))
    assert meta == [(0, "n"), (0, "t"), (1, "n")]
    assert np.allclose(G, np.array([NP0, VF0, NP1 + 0.3 * VF1]).T, atol=1e-15)
    with pytest.raises(ValueError):
        reaction_columns(st, ("slide+",))
    with pytest.raises(ValueError):
        force_targets(st, ("slide+",), 0.5, (1.0,))


# ---------------------------------------------------------------------------------------------------------------
# press checks


def test_a_normalized_press_check_refuses_at_and_below_press_tol_only() -> None:
    """Without a scale, n_W_d is the normalized n'^T B^-1 d / (|n'| |B^-1 d|): refused at PRESS_TOL, accepted above
    it (1.5 PRESS_TOL and just above PRESS_TOL)."""
    with pytest.raises(IllPosedError, match="contact 2: sliding slide\\+ is ill-posed"):
        check_presses(2, "slide+", PRESS_TOL)
    check_presses(2, "slide+", 1.5 * PRESS_TOL)
    check_presses(2, "slide+", math.nextafter(PRESS_TOL, 1.0))


def _pair(M: list[list[float]]) -> tuple[list[SimpleNamespace], list[tuple[float, float, float]]]:
    """Two contacts with n'_0 = x, n'_1 = y and B^-1 d_j such that n'_i . B^-1 d_j = M[i][j] (exactly)."""
    contacts = [SimpleNamespace(scalars=SimpleNamespace(n_prime=(1.0, 0.0, 0.0))),
                SimpleNamespace(scalars=SimpleNamespace(n_prime=(0.0, 1.0, 0.0)))]
    return contacts, [(M[0][0], M[1][0], 0.0), (M[0][1], M[1][1], 0.0)]


def test_a_pair_entry_exactly_at_the_tolerance_does_not_press() -> None:
    """With B^-1 d_1 = (-1, -1, 0) the scale is |n'| |B^-1 d_1| = sqrt 2: an entry M_00 = PRESS_TOL sqrt 2 (every
    other entry -1) does not press, so the pair is refused; the next float above it presses, so it is accepted."""
    at = PRESS_TOL * math.sqrt(2.0)
    contacts, Wds = _pair([[at, -1.0], [-1.0, -1.0]])
    with pytest.raises(IllPosedError, match="ill-posed as a pair"):
        check_pair_presses(contacts, [(0.0, 0.0, 0.0)] * 2, Wds)
    contacts, Wds = _pair([[math.nextafter(at, 1.0), -1.0], [-1.0, -1.0]])
    check_pair_presses(contacts, [(0.0, 0.0, 0.0)] * 2, Wds)


def test_a_refused_pair_reports_its_mode_matrix_to_six_decimals() -> None:
    """The refusal shows M_ij = n'_i^T B^-1 d_j rounded to 6 decimals."""
    contacts, Wds = _pair([[-0.1234567, -0.5], [-0.25, -2.0000004]])
    with pytest.raises(IllPosedError) as err:
        check_pair_presses(contacts, [(0.0, 0.0, 0.0)] * 2, Wds)
    assert "([[-0.123457, -0.5], [-0.25, -2.0]])" in str(err.value)
