"""Tests of the exact forward model (synth.forward) against physics, the LCP method and known cases."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from synth.errors import IllPosedError, InputError, SynthError
from synth.forward import predict
from synth.forward.assignments import _tables
from synth.forward.lcp import solve_all
from synth.forward.reference import ForwardModel
from synth.forward.results import GROUP_FACTOR, SEP, STICK, Prediction, Solution
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose

from .states import (
    BOX_FILE,
    ROOT,
    box_state,
    boxed_ranges,
    channel_state,
    degenerate_state,
    distinct,
    lever_state,
    polygon_state,
    random_state,
    wedge_state,
)

Array = NDArray[np.float64]


# ---------------------------------------------------------------------------------------------
# Scenes
# ---------------------------------------------------------------------------------------------














# ---------------------------------------------------------------------------------------------
# Checks in physical space
# ---------------------------------------------------------------------------------------------


def cross(a: Array, b: Array) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def check_physical(state: ContactState, v_c: Array, sol: Solution, rtol: float = 1e-7) -> None:
    """Balance and Coulomb's law of ``sol`` rebuilt from the physical forces at the contact points."""
    B = np.asarray(state.damping)
    p = np.array([state.pose.x, state.pose.y])
    rho = state.rho
    sv = max(float(np.linalg.norm(v_c)), float(np.linalg.norm(sol.v_o)), 1e-300)
    sf = float(np.linalg.norm(B, 2)) * sv + float(np.max(np.abs(sol.lam_n), initial=0.0))
    force, torque = np.zeros(2), 0.0
    omega = float(sol.v_o[2]) / rho
    for k, g in enumerate(state.contacts):
        n = np.asarray(g.n)
        t = np.array([n[1], -n[0]])
        c = np.asarray(g.c)
        ln, lt = float(sol.lam_n[k]), float(sol.lam_t[k])
        f = ln * n + lt * t
        force += f
        torque += cross(c - p, f)
        d = c - p
        v_pt = np.asarray(sol.v_o[:2]) + omega * np.array([-d[1], d[0]])  # material point at c
        vn, vt = float(n @ v_pt), float(t @ v_pt)
        mode = sol.modes[k]
        assert ln >= -rtol * sf, (k, mode, ln)
        if mode == "separate":
            assert abs(ln) <= rtol * sf and abs(lt) <= rtol * sf, (k, ln, lt)
            assert vn >= -rtol * sv, (k, vn)
            continue
        assert abs(vn) <= rtol * sv, (k, mode, vn)
        if mode == "stick":
            assert abs(vt) <= rtol * sv, (k, vt)
            assert abs(lt) <= g.mu * ln + rtol * sf, (k, lt, ln)
        else:
            sense = 1.0 if mode == "slide+" else -1.0
            assert sense * vt > 0, (k, mode, vt)
            assert abs(lt + sense * g.mu * ln) <= rtol * sf, (k, mode, lt, ln)
            assert lt * vt <= rtol * sf * sv, (k, "friction must oppose sliding")
    generalized = np.array([force[0], force[1], torque / rho])
    np.testing.assert_allclose(generalized, B @ (sol.v_o - v_c), atol=rtol * sf)
    np.testing.assert_allclose(sol.reaction, generalized, atol=rtol * sf)
    if sol.indeterminate and sol.lam_n_range is not None and sol.lam_t_range is not None:
        t = rtol * sf
        assert np.all(sol.lam_n_range[:, 0] - t <= sol.lam_n) and np.all(sol.lam_n <= sol.lam_n_range[:, 1] + t)
        assert np.all(sol.lam_t_range[:, 0] - t <= sol.lam_t) and np.all(sol.lam_t <= sol.lam_t_range[:, 1] + t)


def check_against_lcp(state: ContactState, v_c: Array) -> Prediction:
    """Same set of velocities as the LCP enumeration; the LCP's forces lie in predict's (ranges of) forces."""
    pred = predict(state, v_c)
    lcp = solve_all(state, v_c)
    sv = max(1.0, float(np.linalg.norm(v_c)))
    sf = float(np.linalg.norm(state.damping, 2)) * sv
    tol = 1e-6 * sv
    assert all(s.velocity_unique for s in pred.solutions)
    pv = [s.v_o for s in pred.solutions]
    lv = distinct([v for v, _, _ in lcp], tol)
    assert len(distinct(pv, tol)) == len(pv), "predict reported one velocity twice"
    assert len(lv) == len(pv), (pred.status, pv, lv)
    for v, ln, lt in lcp:
        match = [s for s in pred.solutions if float(np.max(np.abs(s.v_o - v))) <= tol]
        assert len(match) == 1, (v, pv)
        s = match[0]
        if s.indeterminate:
            assert s.lam_n_range is not None and s.lam_t_range is not None
            t = 1e-6 * max(sf, 1.0)
            assert np.all(s.lam_n_range[:, 0] - t <= ln) and np.all(ln <= s.lam_n_range[:, 1] + t)
            assert np.all(s.lam_t_range[:, 0] - t <= lt) and np.all(lt <= s.lam_t_range[:, 1] + t)
        else:
            np.testing.assert_allclose(s.lam_n, ln, atol=1e-6 * max(sf, 1.0))
            np.testing.assert_allclose(s.lam_t, lt, atol=1e-6 * max(sf, 1.0))
    return pred


# ---------------------------------------------------------------------------------------------
# Physics and cross-checks on random problems
# ---------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("K", [1, 2, 3, 4])
def test_every_solution_satisfies_balance_and_coulomb_in_physical_space(K: int) -> None:
    """Every reported solution balances forces and torques and obeys Coulomb at the material points."""
    rng = np.random.default_rng(100 + K)
    n_sol = 0
    for trial in range(60 if K < 4 else 25):
        state = random_state(rng, K, mu_max=1.5) if trial % 2 else polygon_state(rng, K)
        for _ in range(3):
            v_c = rng.normal(size=3) * 10.0 ** rng.uniform(-2, 2)
            pred = predict(state, v_c)
            assert pred.status in ("unique", "ambiguous", "none")
            assert (pred.status == "unique") == (len(pred.solutions) == 1 and pred.solutions[0].velocity_unique)
            for sol in pred.solutions:
                check_physical(state, v_c, sol)
                n_sol += 1
    assert n_sol > 0


def jammed_four_contact_state() -> tuple[ContactState, Array]:
    """The four-contact state and command on which HiGHS returned "model_status is Unknown" (issue 11).

    Drawn by ``random_state`` in ``test_every_solution_satisfies_balance_and_coulomb_in_physical_space[4]``
    (trial 15), its values copied exactly.
    """
    rho = 0.853465919115318
    rows = [([0.9342397303452896, 0.3566456592254566], [-2.037360340629003, 0.8786734232853274],
             [1.3647634575401606, -1.433912190945806], 1.1117283590043625),
            ([-0.987194860370556, 0.1595189883931009], [-1.0039844027676974, -0.726712336342925],
             [0.331387519678855, 0.17147356868244645], 1.0574896670823577),
            ([-0.3789853326224812, -0.9254026786523947], [1.1023026180536808, -0.9855639652628112],
             [-1.7748995011425233, 0.4303251976023326], 0.20448901349537973),
            ([-0.669903532888531, 0.742448150798064], [1.3815797812183241, 1.176552042059508],
             [-2.0541766643071666, -1.7317908097199866], 0.676606196550523)]
    cs = tuple(ContactGeometry("B", np.array(n), math.atan2(n[1], n[0]), 0.0, 0.0, np.array(c), np.array(r), 0.5,
                               1.0, rho, mu) for n, c, r, mu in rows)
    B = np.array([[0.5553087600797681, -0.15989836205866087, -0.1410446158595606],
                  [-0.15989836205866087, 1.1368909340956308, 0.8018317860883966],
                  [-0.1410446158595606, 0.8018317860883966, 5.387948013523835]])
    state = ContactState(cs, B, Pose(-0.6725968830888425, -0.5552387676604785, 0.3748994839392905), rho)
    return state, np.array([-3.305310447835968, -38.51353069169074, -90.16794876645169])


def test_the_four_contact_state_highs_failed_on_has_a_free_motion_and_a_jam() -> None:
    """The issue-11 instance: a three-contact lift-off and a jam whose forces equal a brute-force enumeration."""
    state, v_c = jammed_four_contact_state()
    pred = predict(state, v_c, method="reference")
    assert pred.status == "ambiguous" and len(pred.solutions) == 2
    for sol in pred.solutions:
        check_physical(state, v_c, sol)
    free, jam = pred.solutions
    assert free.modes == ("separate", "separate", "separate", "stick") and not free.indeterminate
    assert jam.indeterminate and jam.velocity_unique and np.allclose(jam.v_o, 0.0, atol=1e-9)
    # v_o = 0: every force lam = (lam_n, lam_t) with G lam = -B v_c in the four cones, by the
    # brute-force boxed enumeration over an independent parametrization lam = lam_p + Z y.
    G = np.hstack([state.N, state.F])
    lam_p = np.linalg.lstsq(G, -state.damping @ v_c, rcond=None)[0]
    Z = np.linalg.svd(G)[2][3:].T  # (8, 5) null space of G
    cone = np.zeros((12, 8))
    for k, mu in enumerate(state.mu):
        cone[3 * k, k] = 1.0  # lam_n >= 0
        cone[3 * k + 1, k], cone[3 * k + 1, 4 + k] = mu, -1.0  # mu lam_n - lam_t >= 0
        cone[3 * k + 2, k], cone[3 * k + 2, 4 + k] = mu, 1.0  # mu lam_n + lam_t >= 0
    ref = boxed_ranges(cone @ lam_p, cone @ Z, lam_p, Z)
    assert ref is not None and jam.lam_n_range is not None and jam.lam_t_range is not None
    lo, hi = np.concatenate([jam.lam_n_range[:, 0], jam.lam_t_range[:, 0]]), np.concatenate(
        [jam.lam_n_range[:, 1], jam.lam_t_range[:, 1]])
    assert np.array_equal(np.isinf(lo), np.isinf(ref[0])) and np.array_equal(np.isinf(hi), np.isinf(ref[1]))
    fin = np.isfinite(ref[0])
    np.testing.assert_allclose(lo[fin], ref[0][fin], rtol=1e-7, atol=1e-7 * float(np.max(np.abs(lam_p))))


@pytest.mark.slow
def test_solution_set_matches_lcp_on_random_problems_with_one_and_two_contacts() -> None:
    """The velocities (and forces) of predict equal the Stewart-Trinkle LCP enumeration (1-2 contacts)."""
    rng = np.random.default_rng(7)
    statuses: dict[str, int] = {}
    for trial in range(150):
        K = 1 + trial % 2
        state = random_state(rng, K, mu_max=1.5) if trial % 3 else polygon_state(rng, K)
        v_c = rng.normal(size=3)
        pred = check_against_lcp(state, v_c)
        statuses[pred.status] = statuses.get(pred.status, 0) + 1
    assert statuses.get("ambiguous", 0) >= 3, statuses  # the sample covers ambiguity


@pytest.mark.slow
def test_solution_set_matches_lcp_on_random_problems_with_three_contacts() -> None:
    """The velocities (and forces) of predict equal the Stewart-Trinkle LCP enumeration (3 contacts)."""
    rng = np.random.default_rng(11)
    for _ in range(4):
        state = random_state(rng, 3, mu_max=1.0)
        check_against_lcp(state, rng.normal(size=3))


@pytest.mark.slow
def test_solution_set_matches_lcp_on_the_named_cases() -> None:
    """Box, wedge and the n'.e <= 0 lever agree with the LCP enumeration."""
    cases = [(box_state(), [1, -0.5, 0]), (box_state(), [0.2, -1, 0]), (box_state(), [0, 1, 0]),
             (wedge_state(1.0), [0, -1, 0.3]), (wedge_state(1.0), [0, -1, 1.0]), (wedge_state(0.05), [0, -1, 1.0]),
             (lever_state(1.5), [21 / 19, -17 / 19, 12 / 19])]
    for state, v in cases:
        check_against_lcp(state, np.array(v, dtype=float))


def test_scaling_the_command_scales_every_solution() -> None:
    """Solutions are positively homogeneous in v_c; scaling B scales the forces only."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        state = random_state(rng, 2, mu_max=1.5)
        v_c = rng.normal(size=3)
        base = predict(state, v_c)
        for t in (1e-6, 1e6):
            other = predict(state, t * v_c)
            assert other.status == base.status
            for a, b in zip(base.solutions, other.solutions, strict=True):
                np.testing.assert_allclose(b.v_o, t * a.v_o, atol=1e-9 * t)
                np.testing.assert_allclose(b.lam_n, t * a.lam_n, atol=1e-8 * t * max(1.0, float(np.max(a.lam_n))))
                assert a.modes == b.modes
        heavy = predict(replace(state, damping=state.damping * 1e3), v_c)
        assert heavy.status == base.status
        for a, b in zip(base.solutions, heavy.solutions, strict=True):
            np.testing.assert_allclose(b.v_o, a.v_o, atol=1e-9)
            np.testing.assert_allclose(b.lam_t, 1e3 * a.lam_t, atol=1e-6 * max(1.0, float(np.max(np.abs(a.lam_t)))))


def _one_svd_per_assignment(m: ForwardModel) -> tuple[Array, dict[int, Array], list[bool], list[bool]]:
    """The reference's preparation of the singular assignments written out one at a time (as it was before the
    batching): ``Q``, the null spaces, which assignments are regular and which are velocity families."""
    K, tol = m.K, m.tol
    codes, used, colidx, size, _, pair, _, _, _ = _tables(K)
    nm, D = used.shape
    Wh = np.linalg.inv(m.Bh)
    Rall = np.empty((D, 3))
    Rall[0::2], Rall[1::2] = m.N.T, m.F.T
    Rall /= np.linalg.norm(Rall, axis=1)[:, None]
    Call = np.empty((3, 4 * K))
    Call[:, 0::4], Call[:, 1::4] = m.N, m.F
    Call[:, 2::4], Call[:, 3::4] = m.N - m.mu * m.F, m.N + m.mu * m.F
    Call /= np.linalg.norm(Call, axis=0)
    WC = Wh @ Call
    w = float(np.max(np.abs(Wh).sum(axis=0)))
    M = np.where(pair, (Rall @ WC)[:, colidx].transpose(1, 0, 2), 0.0)
    M[:, np.arange(D), np.arange(D)] += (~used) * w
    Pinv = np.zeros((nm, D, D))
    ok = np.zeros(nm, dtype=bool)
    ri = np.flatnonzero(size <= 3)
    try:
        inv = np.linalg.inv(M[ri])
        good = np.abs(inv).sum(axis=1).max(axis=1) * w * tol < 0.1
        Pinv[ri[good]], ok[ri[good]] = inv[good], True
    except np.linalg.LinAlgError:
        pass
    null: dict[int, Array] = {}
    for i in np.flatnonzero(~ok).tolist():
        U, S, Vt = np.linalg.svd(M[i])
        r = int(np.sum(S > tol * w))
        Pinv[i] = Vt[:r].T @ (U[:, :r].T / S[:r, None])
        if r < D:
            null[i] = Vt[r:].T
    VEL = WC[:, colidx].transpose(1, 0, 2) * used[:, None, :]
    vfam = [False] * nm
    for j, Nn in null.items():
        vn = VEL[j] @ Nn
        vfam[j] = not float(np.max(np.abs(vn))) <= GROUP_FACTOR * tol * max(1.0, float(np.max(np.abs(VEL[j]))))
    return -Pinv @ (Rall[None, :, :] * used[:, :, None]), null, [i not in null for i in range(nm)], vfam


def _eager_family(m: ForwardModel, j: int) -> tuple[Array, Array, Array]:
    """The force family of a statically indeterminate assignment as the reference built it eagerly: one cone row
    per touching contact (``lam_n >= 0``) and two more per sticking one (``mu lam_n -+ lam_t >= 0``)."""
    K = m.K
    crow: list[Array] = []
    for k, ck in enumerate(m._codes[j]):
        if ck == SEP:
            continue
        e = np.zeros(2 * K)
        e[k] = 1.0
        crow.append(e)
        if ck == STICK:
            for sg in (-1.0, 1.0):
                e = np.zeros(2 * K)
                e[k], e[K + k] = m.mu[k], sg
                crow.append(e)
    Cl = np.array(crow).reshape(len(crow), 2 * K)
    Ld = m.P[j] @ m.null[j]
    return Cl, Ld, Cl @ Ld


def _preparation_states(rng: np.random.Generator, n: int) -> list[ContactState]:
    out = []
    for K in (3, 4):
        for i in range(n):
            out.append((random_state, degenerate_state, channel_state)[i % 3](rng, K))
    return out


def test_batched_preparation_equals_one_svd_per_singular_assignment() -> None:
    """The reference's batched SVDs, pseudo-inverses and velocity-family decisions are bit for bit those of one SVD
    per singular assignment, and its force families, prepared on first use, those it built eagerly; on random,
    degenerate (parallel normals, coincident points, mu = 0) and box-in-a-channel states, 3 and 4 contacts."""
    rng = np.random.default_rng(31)
    fams = 0
    for st in _preparation_states(rng, 9):
        m = ForwardModel(st)
        Q, null, regular, vfam = _one_svd_per_assignment(m)
        codes, used = _tables(m.K)[:2]
        # assignments of separating and sticking contacts that the batched inverse does not take are judged on their
        # rows (test_rows_decide_the_rank_of_stick_and_separate_assignments); the regular ones agree to rounding
        rows = np.all((codes == SEP) | (codes == STICK), axis=1)
        assert np.array_equal(m.Q[~rows], Q[~rows])
        both = rows & np.array(regular) & np.array(m.regular)
        assert np.allclose(m.Q[both], Q[both], rtol=1e-9, atol=1e-9 * max(1.0, float(np.abs(Q[both]).max())))
        gen = [j for j in null if not rows[j]]
        assert [j for j in m.null if not rows[j]] == gen and all(np.array_equal(m.null[j], null[j]) for j in gen)
        assert all(m.regular[j] == regular[j] and m.vfam[j] == vfam[j] for j in np.flatnonzero(~rows).tolist())
        for j in m.null:
            got = m._prepared_family(j)
            if m.vfam[j]:
                assert got is None
                continue
            assert got is not None and all(np.array_equal(a, b) for a, b in zip(got, _eager_family(m, j), strict=True))
            fams += 1
        assert m._prepared_family(-1) is None
    assert fams > 100


def test_rows_decide_the_rank_of_stick_and_separate_assignments() -> None:
    """For an assignment of separating and sticking contacts (``M = R_u Wh R_u^T``) that is not regular: its null
    space has the dimension the unit rows ``R_u`` leave (singular values at most ``tol S_1``), every null vector is a
    force that moves nothing (``R_u^T n = 0``), and its velocity map ``I + VEL Q`` satisfies the rows
    (``R_u v_o = 0`` for every command) and is zero when the rows span R^3; on the same states as above."""
    rng = np.random.default_rng(31)
    seen = 0
    for st in _preparation_states(rng, 9):
        m = ForwardModel(st)
        codes, used = _tables(m.K)[:2]
        Rall = np.empty((2 * m.K, 3))
        Rall[0::2], Rall[1::2] = m.N.T, m.F.T
        Rall /= np.linalg.norm(Rall, axis=1)[:, None]
        for j in np.flatnonzero(np.all((codes == SEP) | (codes == STICK), axis=1)).tolist():
            if m.regular[j]:
                continue
            seen += 1
            u = np.flatnonzero(used[j])
            Ru = Rall[u]
            S = np.linalg.svd(Ru, compute_uv=False)
            rank = int(np.sum(S > m.tol * S[0]))
            assert m.null[j].shape[1] == u.size - rank
            assert np.abs(Ru.T @ m.null[j][u]).max() <= 1e-12
            V = np.eye(3) + m.VEL[j] @ m.Q[j]
            assert np.abs(Ru @ V).max() <= 1e-9
            if rank == 3:
                assert np.abs(V).max() <= 1e-9
    assert seen > 50


def test_prepared_model_and_cached_predict_agree() -> None:
    """ForwardModel(state).predict equals predict(state, ..., method="reference") (its one-state cache),
    called repeatedly and alternately."""
    rng = np.random.default_rng(5)
    states = [random_state(rng, 2) for _ in range(3)]
    for i in range(12):
        st = states[i % 3]
        v = rng.normal(size=3)
        a, b = predict(st, v, method="reference"), ForwardModel(st).predict(v)
        assert a.to_dict() == b.to_dict()


# ---------------------------------------------------------------------------------------------
# Known cases
# ---------------------------------------------------------------------------------------------


def test_box_pushed_inside_the_friction_cone_sticks() -> None:
    """Box pushed down and slightly sideways: both corners stick, v_o = 0, the tangential split is indeterminate."""
    st = box_state(0.3)
    sol = predict(st, [0.2, -1, 0]).unique()
    assert sol.modes == ("stick", "stick")
    np.testing.assert_allclose(sol.v_o, 0, atol=1e-12)
    np.testing.assert_allclose(sol.lam_n, [0.45, 0.55], atol=1e-12)  # torque balance fixes the normal forces
    assert sol.indeterminate and sol.lam_t_range is not None
    assert float(np.sum(sol.lam_t)) == pytest.approx(-0.2)
    np.testing.assert_allclose(sol.lam_t_range, [[-0.135, -0.035], [-0.165, -0.065]], atol=1e-9)


@pytest.mark.parametrize(("sense", "mode"), [(1.0, "slide+"), (-1.0, "slide-")])
def test_box_pushed_outside_the_friction_cone_slides_in_the_right_sense(sense: float, mode: str) -> None:
    """Box pushed outside the cone slides along the push with lam_t = -sign(v_t) mu lam_n at both corners."""
    st = box_state(0.3)
    sol = predict(st, [sense * 1.0, -0.5, 0]).unique()
    assert sol.modes == (mode, mode)
    np.testing.assert_allclose(sol.v_o, [sense * (1 - 0.3 * 0.5), 0, 0], atol=1e-12)
    np.testing.assert_allclose(sol.lam_t, -sense * 0.3 * sol.lam_n, atol=1e-12)
    assert float(np.sum(sol.lam_n)) == pytest.approx(0.5)
    assert not sol.indeterminate


def test_box_pulled_away_separates() -> None:
    """Pulling the box up separates both contacts: v_o = v_c, no force."""
    sol = predict(box_state(0.3), [0.3, 1.0, 0.2]).unique()
    assert sol.modes == ("separate", "separate")
    np.testing.assert_allclose(sol.v_o, [0.3, 1.0, 0.2])
    np.testing.assert_allclose(sol.reaction, 0)


def test_wedge_jams_at_high_friction_with_indeterminate_squeeze() -> None:
    """A block wedged between two walls, pushed down and turned into the walls, jams at mu = 1."""
    sol = predict(wedge_state(1.0), [0, -1, 1.0]).unique()
    assert sol.modes == ("stick", "stick")
    np.testing.assert_allclose(sol.v_o, 0, atol=1e-12)
    assert sol.indeterminate and sol.lam_n_range is not None
    assert np.all(np.isinf(sol.lam_n_range[:, 1]))  # any internal squeeze balances itself
    assert np.all(sol.lam_n_range[:, 0] > 0)


def test_wedge_slides_at_low_friction() -> None:
    """The same push at mu = 0.05 slides the block down, both contacts sliding against the slip."""
    sol = predict(wedge_state(0.05), [0, -1, 1.0]).unique()
    assert sol.modes == ("slide+", "slide-")
    assert sol.v_o[1] < -0.5
    np.testing.assert_allclose(sol.v_o[[0, 2]], 0, atol=1e-12)
    assert not sol.indeterminate


def test_peg_in_hole_at_mu_one_is_ambiguous_jammed_beside_sliding() -> None:
    """At mu = 1 a smaller turn lets the wedged block both jam (v_o = 0) and slide down."""
    pred = predict(wedge_state(1.0), [0, -1, 0.3])
    assert pred.status == "ambiguous" and len(pred.solutions) == 2
    jam = [s for s in pred.solutions if np.allclose(s.v_o, 0, atol=1e-12)]
    slide = [s for s in pred.solutions if not np.allclose(s.v_o, 0, atol=1e-12)]
    assert len(jam) == 1 and jam[0].modes == ("stick", "stick") and jam[0].indeterminate
    assert len(slide) == 1 and slide[0].modes == ("slide+", "slide-") and slide[0].v_o[1] < 0
    with pytest.raises(IllPosedError, match="ambiguous"):
        pred.unique()


def test_contact_with_negative_n_dot_e_admits_separate_stick_and_slide_at_once() -> None:
    """With n'.e_minus < 0 (|r| = 3 rho, mu = 1.5) one command has separating, sticking and sliding solutions."""
    st = lever_state(1.5)
    assert st.contacts[0].ne_minus < 0
    v_c = np.array([21, -17, 12]) / 19  # n'.v_c = 1, v_f.v_c = 3
    pred = predict(st, v_c)
    assert pred.status == "ambiguous"
    assert sorted(s.modes[0] for s in pred.solutions) == ["separate", "slide+", "stick"]
    by_mode = {s.modes[0]: s for s in pred.solutions}
    np.testing.assert_allclose(by_mode["separate"].v_o, v_c)
    np.testing.assert_allclose(by_mode["stick"].v_o, 0, atol=1e-12)
    np.testing.assert_allclose(by_mode["stick"].lam_n, [17 / 19])
    np.testing.assert_allclose(by_mode["slide+"].lam_n, [2 / 7])  # n'.v_c / -n'.(n' - mu v_f) = 1 / 3.5
    for s in pred.solutions:
        check_physical(st, v_c, s)


def test_degenerate_sliding_gives_a_velocity_family() -> None:
    """With n'^T B^-1 (n' - mu v_f) = 0 and a tangent command, the sliding velocities form a segment."""
    st = lever_state(10 / 9)
    v_c = np.array([1.0, 0.0, 0.0]) - 0.0 * np.array([0.0, 1.0, 3.0])  # n'.v_c = 0, v_f.v_c = 1
    pred = predict(st, v_c)
    assert pred.status == "ambiguous" and len(pred.solutions) == 1
    fam = pred.solutions[0]
    assert not fam.velocity_unique and fam.indeterminate and fam.v_o_range is not None
    # v_o = v_c + lam_n (n' - mu v_f) for 0 <= lam_n <= 9/19 (where the slip v_f.v_o reaches 0)
    e = np.array([0, 1, 3]) - 10 / 9 * np.array([1, 0, 3])
    ends = np.stack([v_c, v_c + 9 / 19 * e], axis=1)
    np.testing.assert_allclose(fam.v_o_range, np.sort(ends, axis=1), atol=1e-9)
    assert fam.lam_n_range is not None
    np.testing.assert_allclose(fam.lam_n_range, [[0, 9 / 19]], atol=1e-9)
    check_physical(st, v_c, fam)
    with pytest.raises(IllPosedError):
        pred.unique()


# ---------------------------------------------------------------------------------------------
# Propositions 3 and 4 (one contact, B = b I)
# ---------------------------------------------------------------------------------------------


def paper_reaction(g: ContactGeometry, g_A: Array) -> Array:
    """Prop. 3: -g_f inside the generalized cone, else -g_f projected along t_p onto the cone edge.

    ``g_f`` is the component of ``g_A`` in the friction plane (normal ``t_r``); the plane is
    spanned by ``n_hat`` and ``t_p = n_hat x t_r_hat``, the cone by ``n' +- mu v_f``.
    """
    n_prime = np.array([g.n[0], g.n[1], (g.n[0] * g.r[1] - g.n[1] * g.r[0]) / g.rho])
    v_f = np.array([g.n[1], -g.n[0], (g.n[0] * g.r[0] + g.n[1] * g.r[1]) / g.rho])
    t_r = np.array([-g.r[1], g.r[0], g.rho])
    n_hat, tr_hat = n_prime / np.linalg.norm(n_prime), t_r / np.linalg.norm(t_r)
    t_p = np.cross(n_hat, tr_hat)
    g_f = g_A - (g_A @ tr_hat) * tr_hat
    a, c = -float(g_f @ n_hat), -float(g_f @ t_p)  # -g_f in the (n_hat, t_p) plane; a > 0 pushes in
    edges = [u / np.linalg.norm(u) for u in (n_prime + g.mu * v_f, n_prime - g.mu * v_f)]
    slopes = [float(e @ t_p) / float(e @ n_hat) for e in edges]
    lo, hi = min(slopes), max(slopes)
    if lo <= c / a <= hi:
        return np.asarray(-g_f)
    e = edges[int(np.argmax(slopes))] if c / a > hi else edges[int(np.argmin(slopes))]
    return np.asarray(a / float(e @ n_hat) * e)


def test_propositions_3_and_4_for_one_contact_with_scalar_damping() -> None:
    """Reaction = Prop. 3's decomposition of g_A = b v_c; b v_o = g_A + g_R lies in the tangent plane (Prop. 4)."""
    rng = np.random.default_rng(34)
    n_done = n_stick = 0
    while n_done < 150:
        st = random_state(rng, 1, mu_max=1.0, spd=False)
        g = st.contacts[0]
        if min(g.ne_plus, g.ne_minus) <= 0.05:
            continue
        b = float(st.damping[0, 0])
        v_c = rng.normal(size=3)
        if float(g.n_prime @ v_c) >= 0:
            v_c = v_c - 2 * float(g.n_prime @ v_c) / float(g.n_prime @ g.n_prime) * g.n_prime  # push in
        g_A = b * v_c
        g_R = paper_reaction(g, g_A)
        g_N = g_A + g_R
        assert abs(float(g.n_prime @ g_N)) <= 1e-9 * np.linalg.norm(g_A) * np.linalg.norm(g.n_prime)
        sol = predict(st, v_c).unique()
        np.testing.assert_allclose(sol.reaction, g_R, atol=1e-9 * np.linalg.norm(g_A))
        np.testing.assert_allclose(b * sol.v_o, g_N, atol=1e-9 * np.linalg.norm(g_A))
        n_stick += sol.modes == ("stick",)
        n_done += 1
    assert 10 < n_stick < 140  # both branches of Prop. 3 are exercised


def test_pulling_away_from_one_contact_has_no_reaction() -> None:
    """g_A pointing out of the C-face (n'.v_c > 0) gives no reaction: the net force is g_A."""
    rng = np.random.default_rng(35)
    for _ in range(30):
        st = random_state(rng, 1, mu_max=1.0, spd=False)
        g = st.contacts[0]
        if min(g.ne_plus, g.ne_minus) <= 0.05:
            continue
        v_c = rng.normal(size=3)
        v_c = v_c + (abs(float(g.n_prime @ v_c)) + 0.1) * g.n_prime / float(g.n_prime @ g.n_prime)
        sol = predict(st, v_c).unique()
        assert sol.modes == ("separate",)
        np.testing.assert_allclose(sol.v_o, v_c)


# ---------------------------------------------------------------------------------------------
# Mode boundaries
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("offset", [0.0, 1e-13, -1e-13])
def test_command_on_the_cone_edge_is_reported_once(offset: float) -> None:
    """A push exactly along (or within rounding of) a cone edge gives one solution, neither lost nor doubled."""
    rng = np.random.default_rng(8)
    for _ in range(20):
        st = random_state(rng, 1, mu_max=1.0)
        g = st.contacts[0]
        if min(g.ne_plus, g.ne_minus) <= 0.05:
            continue
        e = g.n_prime - g.mu * g.v_f
        v_c = -np.linalg.solve(st.damping, e)  # B v_c = -e: the balance holds with lam = (1, -mu), v_o = 0
        v_c = v_c + offset * np.linalg.norm(v_c) * g.v_f
        pred = predict(st, v_c)
        assert pred.status == "unique", [(s.modes, s.v_o) for s in pred.solutions]
        sol = pred.solutions[0]
        np.testing.assert_allclose(sol.v_o, 0, atol=1e-9 * np.linalg.norm(v_c))
        np.testing.assert_allclose([sol.lam_n[0], sol.lam_t[0]], [1, -g.mu], atol=1e-8)
    box = predict(box_state(0.3), [0.3, -1.0, 0.0])  # the box's face contact exactly on its cone edge
    assert box.status == "unique" and box.solutions[0].modes == ("stick", "stick")
    np.testing.assert_allclose(box.solutions[0].lam_t, -0.3 * box.solutions[0].lam_n, atol=1e-12)


def test_tangent_command_keeps_contact_without_force() -> None:
    """A command in the tangent plane (n'.v_c = 0) is followed exactly, with zero contact force."""
    rng = np.random.default_rng(9)
    for _ in range(20):
        st = random_state(rng, 1, mu_max=1.0)
        g = st.contacts[0]
        v = rng.normal(size=3)
        v_c = v - float(g.n_prime @ v) / float(g.n_prime @ g.n_prime) * g.n_prime
        pred = predict(st, v_c)
        sols = [s for s in pred.solutions if np.allclose(s.v_o, v_c, atol=1e-9)]
        assert len(sols) == 1 and sols[0].modes == ("separate",)
        np.testing.assert_allclose(sols[0].reaction, 0, atol=1e-12)
        for s in pred.solutions:
            check_physical(st, v_c, s)
    sol = predict(box_state(0.3), [1.0, 0.0, 0.0]).unique()
    np.testing.assert_allclose(sol.v_o, [1, 0, 0])
    assert sol.modes == ("separate", "separate")


@pytest.mark.parametrize("K", [0, 1, 2, 3, 4])
def test_zero_command_gives_rest_without_force(K: int) -> None:
    """v_c = 0: the object stays at rest with no contact force (0 to 4 contacts)."""
    rng = np.random.default_rng(40 + K)
    for _ in range(5):
        st = random_state(rng, K, mu_max=0.8)
        pred = predict(st, np.zeros(3))
        rest = [s for s in pred.solutions if np.allclose(s.v_o, 0)]
        assert len(rest) == 1
        np.testing.assert_allclose(rest[0].lam_n, 0)
        np.testing.assert_allclose(rest[0].lam_t, 0)
        assert rest[0].modes == ("separate",) * K
    sol = predict(box_state(), [0, 0, 0]).unique()
    assert not sol.indeterminate  # the family of the two sticking corners collapses to zero force


def test_no_contacts_moves_as_commanded() -> None:
    """Without contacts v_o = v_c."""
    st = ContactState((), np.eye(3), Pose(0, 0, 0), 1.0)
    sol = predict(st, [1, 2, 3]).unique()
    np.testing.assert_allclose(sol.v_o, [1, 2, 3])
    assert sol.modes == ()


# ---------------------------------------------------------------------------------------------
# API and input errors
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [[1.0, 2.0], [[1.0, 2.0, 3.0]], [1.0, math.nan, 0.0], [math.inf, 0, 0], "abc",
                                 None])
def test_bad_command_raises_a_clear_value_error(bad: Any) -> None:
    """A command that is not three finite numbers raises InputError (a ValueError and SynthError)."""
    with pytest.raises(InputError, match="commanded velocity") as info:
        predict(box_state(), bad)
    assert isinstance(info.value, ValueError) and isinstance(info.value, SynthError)


def test_bad_state_or_tolerance_raises_input_error() -> None:
    """Five contacts, a damping that is not SPD, or a bad tol raise InputError."""
    rng = np.random.default_rng(1)
    with pytest.raises(InputError, match="at most 4"):
        predict(random_state(rng, 5), [0, -1, 0])
    st = box_state()
    with pytest.raises(InputError, match="positive definite"):
        predict(replace(st, damping=np.diag([1.0, -1.0, 1.0])), [0, -1, 0])
    with pytest.raises(InputError, match="symmetric"):
        predict(replace(st, damping=np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]])), [0, -1, 0])
    for tol in (0.0, -1e-9, math.nan, 1.0):
        with pytest.raises(InputError, match="tol"):
            predict(st, [0, -1, 0], tol=tol)


def test_prediction_unique_and_to_dict() -> None:
    """unique() returns the single solution or raises IllPosedError; to_dict() is strict JSON."""
    pred = predict(box_state(), [1, -0.5, 0])
    d = pred.to_dict()
    assert d["status"] == "unique" and set(d["solutions"][0]) >= {"v_o", "modes", "lam_n", "lam_t", "reaction",
                                                                  "indeterminate"}
    json.dumps(d, allow_nan=False)
    jam = predict(wedge_state(1.0), [0, -1, 1.0]).to_dict()
    assert jam["solutions"][0]["lam_n_range"][0][1] is None  # unbounded end
    json.dumps(jam, allow_nan=False)
    with pytest.raises(IllPosedError, match="no quasi-static solution"):
        Prediction("none", ()).unique()


# ---------------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------------


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def test_cli_predict_json() -> None:
    """`synth predict problems/box-on-table.toml --velocity 1,-0.5,0 --json` prints the prediction."""
    r = run_cli("predict", "problems/box-on-table.toml", "--velocity", "1,-0.5,0", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "unique"
    (sol,) = d["solutions"]
    assert sol["modes"] == ["slide+", "slide+"]
    np.testing.assert_allclose(sol["v_o"], [0.85, 0, 0], atol=1e-12)
    assert set(sol) >= {"v_o", "modes", "lam_n", "lam_t", "reaction"}


@pytest.mark.slow
def test_cli_predict_table_and_bad_velocity() -> None:
    """The human output is a table of modes and forces; a bad --velocity is an argparse error, not a traceback."""
    r = run_cli("predict", "problems/box-on-table.toml", "--velocity", "0.2,-1,0")
    assert r.returncode == 0, r.stderr
    assert "unique" in r.stdout and "stick" in r.stdout and "forces indeterminate" in r.stdout
    for bad in ("1,2", "1,x,0", "1,nan,0"):
        r = run_cli("predict", "problems/box-on-table.toml", "--velocity", bad)
        assert r.returncode == 2
        assert "--velocity" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_cli_predict_prints_a_huge_command_exactly_scaled() -> None:
    """`--velocity=1e308,-1e308,0` prints 1e308 times the motion of (1, -1, 0), not NaN shown as 0 (issue 10)."""
    r = run_cli("predict", "problems/box-on-table.toml", "--velocity=1e308,-1e308,0", "--json")
    assert r.returncode == 0, r.stderr
    (sol,) = json.loads(r.stdout)["solutions"]
    ref = predict(box_state(), [1.0, -1.0, 0.0]).unique()
    assert sol["modes"] == list(ref.modes) == ["slide+", "slide+"]
    for key in ("v_o", "lam_n", "lam_t", "reaction"):
        np.testing.assert_allclose(sol[key], 1e308 * getattr(ref, key), rtol=1e-12, atol=1e-12 * 1e308)
    r = run_cli("predict", "problems/box-on-table.toml", "--velocity=1e308,-1e308,0")
    assert r.returncode == 0 and "v_o = (7e+307, 0, 0)" in r.stdout and "nan" not in r.stdout, r.stdout


def test_cli_predict_of_a_motion_beyond_the_floats_is_a_one_line_error() -> None:
    """A command whose motion overflows (sliding speed 3.4e308) exits 1 with one line naming it, no traceback."""
    r = run_cli("predict", "problems/box-on-table.toml", "--velocity=1.7e308,0,1.7e308")
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert r.stdout == "" and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "not representable" in r.stderr and "1.7e+308" in r.stderr


@pytest.mark.parametrize("method", ["auto", "reference"])
def test_an_overflowing_motion_is_an_input_error_never_nan(method: str) -> None:
    """Velocities or forces beyond 1.8e308 (huge command or damping) raise InputError; nothing is NaN."""
    with pytest.raises(InputError, match="not representable"):
        predict(box_state(), [1.7e308, 0.0, 1.7e308], method=method)
    with pytest.raises(InputError, match="force.*not representable"):  # B = 1e300: forces of 1e310
        predict(box_state(damping=1e300), [0.0, -1e10, 0.0], method=method)
    sol = predict(box_state(damping=1e300), [0.0, -1e-10, 0.0], method=method).unique()  # forces of 1e290
    np.testing.assert_allclose(sol.lam_n.sum(), 1e290, rtol=1e-12)
    sol = predict(box_state(damping=1e300), [0.0, 1e10, 0.0], method=method).unique()  # lifts off: no force
    assert sol.modes == ("separate", "separate") and np.all(sol.lam_n == 0) and np.all(np.isfinite(sol.v_o))


SCALE_STATES = [("box", box_state()), ("lever", lever_state(0.5)), ("wedge", wedge_state(0.6))] + [
    (f"random-{K}-{i}", random_state(np.random.default_rng(40 + 10 * K + i), K)) for K in (1, 2, 3) for i in range(3)]


def _values(sol: Solution) -> Array:
    """Every velocity and force of ``sol`` (finite range ends only), as one vector."""
    parts = [sol.v_o, sol.lam_n, sol.lam_t, sol.reaction, sol.normal_speed, sol.sliding_speed]
    parts += [r.ravel() for r in (sol.lam_n_range, sol.lam_t_range, sol.v_o_range) if r is not None]
    return np.concatenate(parts)


@pytest.mark.parametrize("method", ["auto", "reference"])
@pytest.mark.parametrize(("name", "state"), SCALE_STATES, ids=[n for n, _ in SCALE_STATES])
def test_scaling_the_command_scales_every_velocity_and_force(name: str, state: ContactState, method: str) -> None:
    """v_c -> c v_c (c = 1e-300 ... 1e300, and powers of two) scales the motion by c while representable."""
    rng = np.random.default_rng(len(name))
    for _ in range(4):
        v = rng.normal(size=3)
        base = predict(state, v, method=method)
        vals = [_values(s) for s in base.solutions]
        top = max(float(np.max(np.abs(x[np.isfinite(x)]), initial=0.0)) for x in vals)
        for c, exact in [(10.0**k, False) for k in range(-300, 301, 25)] + [(2.0**k, True) for k in (-990, -600, 600,
                                                                                                     1000)]:
            if top * c > 1e307 * 4:  # beyond the floats (the exact limit is tested above)
                with pytest.raises(InputError, match="not representable"):
                    predict(state, c * v, method=method)
                continue
            pred = predict(state, c * v, method=method)
            assert pred.status == base.status and len(pred.solutions) == len(base.solutions), (c, pred.status)
            for s0, s1, x0 in zip(base.solutions, pred.solutions, vals, strict=True):
                assert s1.modes == s0.modes and s1.indeterminate == s0.indeterminate
                x1 = _values(s1)
                assert np.array_equal(np.isinf(x1), np.isinf(x0))
                fin = np.isfinite(x0)
                if exact and method == "reference":  # a power of two changes no rounding
                    assert np.array_equal(x1[fin], c * x0[fin]), c
                else:
                    np.testing.assert_allclose(x1[fin], c * x0[fin], rtol=1e-12, atol=1e-12 * c * max(top, 1.0))


def test_cli_predict_table_names_non_finite_numbers(monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """The predict table prints nan / inf / -inf for non-finite values (never 0), and tiny values at their scale."""
    import synth.cli as cli
    import synth.forward as fwd

    nan, inf = math.nan, math.inf
    z = np.zeros(2)
    odd = Solution(np.array([nan, inf, -inf]), ("stick", "stick"), np.array([nan, 1.0]), z, np.zeros(3), True,
                   np.array([[0.0, inf], [1.0, 1.0]]), np.array([[-inf, inf], [0.0, 0.0]]), None, z.copy(), z.copy())
    monkeypatch.setattr(fwd, "predict", lambda state, v: Prediction("unique", (odd,)))
    assert cli.main(["predict", str(BOX_FILE), "--velocity=1e-20,-1e-20,0"]) == 0
    out = capsys.readouterr().out
    assert "v_o = (nan, inf, -inf)" in out and "v_c = (1e-20, -1e-20, 0)" in out
    assert "lam_n in [0, inf], lam_t in [-inf, inf]" in out
    assert out.splitlines()[4].split()[-4] == "nan"  # lam_n of contact 0
