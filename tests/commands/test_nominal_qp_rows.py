"""The nominal QP (synth.commands.qp.nominal) against the geometry and the formulation it poses.

In ``y = (v_o, lam)`` the QP is ``min |v_o - v_t|^2 + w_f push^2 sum_j ((lam_j - lam*_j) / lam*_j)^2`` subject to, per
contact, ``lam_n >= 0``, ``sigma v_f . v_o >= 0`` (sliding) or ``|lam_t| <= mu lam_n`` (sticking), ``n' . v_o = 0`` and
``v_f . v_o = 0`` (sticking); the command is ``v_c = v_o - B^-1 G lam``. Here: every row against the exact gap function
(finite differences) and the exact rigid motion of the contact point, the reaction columns against the generalized
force of the Coulomb cone's edges, the objective against that formula, the target split against ``|B^-1 g*| = push``,
daqp's solution against the optimality conditions and the quasi-static balance, and the refusals (one sliding contact
not pressed by its reaction, two never pressed) on both sides of the relative tolerance ``PRESS_TOL``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from synth import IllPosedError, load_problem
from synth.commands.qp.build import CommandQP, build_command_qp
from synth.commands.qp.nominal import build_nominal_qp, build_nominal_qp_floats, nominal_parts
from synth.commands.result import PRESS_TOL
from synth.geometry.contact import ContactGeometry, gap_and_normal
from synth.geometry.desired import SLIDING_SENSE
from synth.geometry.state import ContactState, contact_state
from synth.model.problem import Pose
from tests.forward.states import random_state

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted(p for p in (ROOT / "problems").glob("*.toml") if 1 <= len(load_problem(p).contacts) <= 2)
MODES = ("slide+", "slide-", "stick")


def _contact(n: tuple[float, float], r: tuple[float, float], rho: float, mu: float) -> ContactGeometry:
    """A type-B contact with unit normal ``n`` and lever ``r = (x, y) - c``, the reference point at the origin."""
    rr = np.array(r, dtype=float)
    return ContactGeometry("B", np.array(n, dtype=float), math.atan2(n[1], n[0]), 0.0, 0.0, -rr, rr, 0.5, 1.0, rho,
                           mu)


def _state(contacts: tuple[ContactGeometry, ...], W: np.ndarray) -> ContactState:
    """The contacts with damping ``B = W^-1``, its inverse exactly ``W``."""
    return ContactState.with_inverse(contacts, np.linalg.inv(W), Pose(0.0, 0.0, 0.0), contacts[0].rho,
                                     np.array(W, dtype=float))


def _edge(g: ContactGeometry, mode: str) -> np.ndarray:
    """The reaction direction of one contact's normal force: the sliding cone edge ``n' - sigma mu v_f``, ``n'`` when
    sticking."""
    return g.n_prime - SLIDING_SENSE[mode] * g.mu * g.v_f


def _columns(state: ContactState, modes: tuple[str, ...]) -> list[np.ndarray]:
    """The reaction columns in variable order: per contact its edge, then ``v_f`` for a sticking one."""
    out: list[np.ndarray] = []
    for g, m in zip(state.contacts, modes, strict=True):
        out.append(_edge(g, m))
        if SLIDING_SENSE[m] == 0:
            out.append(g.v_f)
    return out


def _mode_sets(K: int) -> list[tuple[str, ...]]:
    """Every contact sticking, every one sliding either way, and (two contacts) one sticking beside one sliding."""
    return [("stick",) * K, ("slide+",) * K, ("slide-",) * K] + ([("stick", "slide-"), ("slide+", "stick")] if K == 2
                                                                else [])


def _random_modes(rng: np.random.Generator, K: int) -> tuple[str, ...]:
    return tuple(str(m) for m in rng.choice(MODES, size=K))


def _posed(state: ContactState, modes: tuple[str, ...], vt: tuple[float, float, float], **kw: object) -> bool:
    """Whether the nominal QP is posed for these data (not refused as ill-posed)."""
    try:
        nominal_parts(state, modes, vt, push=0.5, **kw)  # type: ignore[arg-type]
    except IllPosedError:
        return False
    return True


# --- the rows against the geometry --------------------------------------------------------------------------------


def _material_point_velocity(g: ContactGeometry, pose: Pose, v: np.ndarray, rho: float) -> np.ndarray:
    """Velocity in {W} of the mobile object's material point at the contact point under the rigid motion ``v``
    (``omega = v_q / rho`` about the reference point)."""
    w = v[2] / rho
    arm = g.c - np.array([pose.x, pose.y])
    return np.array([v[0] - w * arm[1], v[1] + w * arm[0]])


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_equality_rows_are_the_gap_rate_and_the_contact_points_sliding_speed(path: Path) -> None:
    """At each problem's start, for random motions v: the row of n'_k gives the rate of the exact gap function along v
    (central differences) and the normal speed of the contact point's material point under the rigid motion; the row
    of v_f_k (sticking) its sliding speed along t = (n_y, -n_x); a sliding contact's row -sigma v_f_k . v_o <= 0 is
    minus sigma times that speed. The lam part of every one of these rows is zero."""
    pr = load_problem(path)
    st = contact_state(pr)
    rng = np.random.default_rng(7)
    K = len(st.contacts)
    for modes in _mode_sets(K):
        if not _posed(st, modes, (0.0, 0.0, 0.0)):
            continue
        qp = build_nominal_qp_floats(st, modes, (0.0, 0.0, 0.0), push=0.5)
        eq = iter(qp.A)
        slide_rows = iter(r for r in qp.G if np.count_nonzero(r[:3]))
        n_rows, t_rows = [], {}
        for k, m in enumerate(modes):  # per contact: n', then v_f when sticking
            n_rows.append(next(eq))
            if SLIDING_SENSE[m] == 0:
                t_rows[k] = next(eq)
        assert next(eq, None) is None
        s_rows = {k: next(slide_rows) for k, m in enumerate(modes) if SLIDING_SENSE[m] != 0}
        for _ in range(5):
            v = rng.normal(size=3)
            for k, (spec, g) in enumerate(zip(pr.contacts, st.contacts, strict=True)):
                h = 1e-6
                p = np.array([pr.start.x, pr.start.y, pr.start.phi])
                step = h * np.array([v[0], v[1], v[2] / pr.rho])
                rate = (gap_and_normal(pr, spec, *(p + step))[0] - gap_and_normal(pr, spec, *(p - step))[0]) / (2 * h)
                assert not n_rows[k][3:].any()
                assert n_rows[k][:3] @ v == pytest.approx(rate, rel=1e-6, abs=1e-8)
                u = _material_point_velocity(g, pr.start, v, pr.rho)
                assert n_rows[k][:3] @ v == pytest.approx(g.n @ u, rel=1e-12, abs=1e-12)
                slip = float(np.array([g.n[1], -g.n[0]]) @ u)
                if k in t_rows:
                    assert not t_rows[k][3:].any()
                    assert t_rows[k][:3] @ v == pytest.approx(slip, rel=1e-12, abs=1e-12)
                else:
                    assert not s_rows[k][3:].any()
                    sig = SLIDING_SENSE[modes[k]]
                    assert s_rows[k][:3] @ v == pytest.approx(-sig * slip, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_reaction_columns_are_the_generalized_forces_of_the_coulomb_cone(path: Path) -> None:
    """Each reaction column of the command map (v_c = v_o - B^-1 G lam) is B^-1 times the generalized force
    (F_x, F_y, tau / rho) of a unit physical force at the contact point: along the cone edge n - sigma mu t for a
    sliding contact's normal force (against its sliding), along n and t for a sticking contact's two forces."""
    pr = load_problem(path)
    st = contact_state(pr)
    K = len(st.contacts)
    for modes in _mode_sets(K):
        if not _posed(st, modes, (0.0, 0.0, 0.0)):
            continue
        qp = build_nominal_qp_floats(st, modes, (0.0, 0.0, 0.0), push=0.5)
        assert qp.command_map is not None
        for col in qp.columns:
            g = st.contacts[col.k]
            t = np.array([g.n[1], -g.n[0]])
            sig = SLIDING_SENSE[modes[col.k]]
            F = t if col.kind == "t" else g.n - sig * g.mu * t
            arm = g.c - np.array([pr.start.x, pr.start.y])
            gen = np.array([F[0], F[1], (arm[0] * F[1] - arm[1] * F[0]) / pr.rho])
            np.testing.assert_allclose(-qp.command_map[:, col.index], np.linalg.solve(pr.damping, gen),
                                       rtol=0, atol=1e-12 * max(1.0, float(np.abs(gen).max())))


# --- the QP's data ------------------------------------------------------------------------------------------------


def _random_case(rng: np.random.Generator, K: int) -> tuple[ContactState, tuple[str, ...], tuple[float, float, float]]:
    st = random_state(rng, K)
    return st, _random_modes(rng, K), tuple(float(x) for x in rng.normal(size=3))  # type: ignore[return-value]


def test_float_path_equals_build_nominal_qp_bit_for_bit_on_random_states() -> None:
    """On random one- and two-contact states, modes, motions, pushes and force weights, build_nominal_qp (arrays in)
    and build_nominal_qp_floats (plain floats in) give the same QP to the last bit, or both refuse it."""
    rng = np.random.default_rng(3)
    compared = 0
    for i in range(200):
        st, modes, vt = _random_case(rng, 1 + i % 2)
        push, fw = float(rng.uniform(0.1, 3.0)), float(rng.uniform(0.01, 5.0))
        try:
            a = build_nominal_qp_floats(st, modes, vt, push=push, force_weight=fw)
        except IllPosedError:
            with pytest.raises(IllPosedError):
                build_nominal_qp(st, modes, np.array(vt), np.zeros(0), push=push, force_weight=fw)
            continue
        b = build_nominal_qp(st, modes, np.array(vt), a.targets, push=push, force_weight=fw)
        pairs: list[tuple[Any, Any]] = [(a.P, b.P), (a.q, b.q), (a.G, b.G), (a.h, b.h), (a.A, b.A), (a.b, b.b),
                                         (a.command_map, b.command_map), (a.targets, b.targets),
                                         *zip(a.stacked, b.stacked, strict=True)]
        for x, y in pairs:
            assert np.array_equal(x, y)
        assert a.scale == b.scale and a.columns == b.columns
        compared += 1
    assert compared >= 100


def _objective(y: np.ndarray, vt: tuple[float, float, float], targets: np.ndarray, push: float, fw: float) -> float:
    """``|v_o - v_t|^2 + w_f push^2 sum_j ((lam_j - lam*_j) / s_j)^2``, ``s_j = lam*_j`` (the largest |lam*| for a
    zero target)."""
    s = np.where(targets != 0, targets, np.abs(targets).max())
    return float(np.sum((y[:3] - np.array(vt)) ** 2) + fw * push**2 * np.sum(((y[3:] - targets) / s) ** 2))


def test_objective_is_velocity_tracking_plus_relative_force_error() -> None:
    """For random y, 1/2 y'Py + q'y differs from |v_o - v_t|^2 + w_f push^2 sum ((lam - lam*) / lam*)^2 by a constant,
    with w_f as given and, by default, w_f = 0.1 (nominal_parts, build_nominal_qp_floats and build_nominal_qp)."""
    rng = np.random.default_rng(5)
    checked = 0
    for i in range(60):
        st, modes, vt = _random_case(rng, 1 + i % 2)
        push, fw = float(rng.uniform(0.1, 3.0)), float(rng.uniform(0.01, 5.0))
        try:
            pa = nominal_parts(st, modes, vt, push=push)
        except IllPosedError:
            continue
        tg = np.array(pa.targets)
        qps = [(pa.P, pa.q, 0.1), (build_nominal_qp_floats(st, modes, vt, push=push).P,
                                   build_nominal_qp_floats(st, modes, vt, push=push).q, 0.1)]
        for qp in (build_nominal_qp_floats(st, modes, vt, push=push, force_weight=fw),
                   build_nominal_qp(st, modes, np.array(vt), tg, push=push, force_weight=fw)):
            qps.append((qp.P, qp.q, fw))
        pf = nominal_parts(st, modes, vt, push=push, force_weight=fw)
        qps.append((pf.P, pf.q, fw))
        for P, q, w in qps:
            ys = [np.asarray(rng.normal(size=P.shape[0])) for _ in range(3)]
            vals = [float(0.5 * y @ P @ y + q @ y) - _objective(y, vt, tg, push, w) for y in ys]
            assert max(vals) - min(vals) <= 1e-9 * max(1.0, max(abs(v) for v in vals))
        checked += 1
    assert checked >= 30


def test_nominal_qp_is_the_general_qp_in_other_coordinates_for_any_targets() -> None:
    """With targets of any sign, zero ones included (weighted relative to the largest |lam*|), the nominal QP at y and
    build_command_qp's at x = T y have equal objectives up to a constant and the same constraint residuals."""
    rng = np.random.default_rng(9)
    for i in range(40):
        st, modes, vt = _random_case(rng, 1 + i % 2)
        try:
            tg0 = nominal_parts(st, modes, vt, push=0.7).targets
        except IllPosedError:
            continue
        tg = np.array(tg0) * rng.choice([-1.0, 1.0], size=len(tg0)) * rng.uniform(0.5, 2.0, size=len(tg0))
        nz = np.flatnonzero(tg)
        if len(nz) > 1:  # (one nonzero target at least: the weights are relative to the largest)
            tg[int(rng.choice(nz))] = 0.0
        nom = build_nominal_qp(st, modes, np.array(vt), tg, push=0.7, force_weight=0.3)
        gen = build_command_qp([st], modes, np.array(vt), tg, push=0.7, force_weight=0.3)
        T = np.eye(nom.n)
        T[:3] = nom.command_map
        diffs: list[float] = []
        for _ in range(4):
            y = rng.normal(size=nom.n)
            x = T @ y
            diffs.append(float(0.5 * y @ nom.P @ y + nom.q @ y - (0.5 * x @ gen.P @ x + gen.q @ x)))
            for a, b in (((gen.G @ x - gen.h), (nom.G @ y - nom.h)), ((gen.A @ x - gen.b), (nom.A @ y - nom.b))):
                np.testing.assert_allclose(np.sort(a), np.sort(b), rtol=0, atol=1e-9)
        assert max(diffs) - min(diffs) <= 1e-9 * max(1.0, max(abs(d) for d in diffs))


def test_columns_name_every_force_and_the_command_map_uses_the_given_inverse_damping() -> None:
    """Column j is scenario 0's force j at y[3 + j]: per contact its normal force, then the tangential one when
    sticking; v_c = v_o - W G lam with W the B^-1 passed as W_rows (not the state's), G the cone edge (sliding),
    n' and v_f (sticking)."""
    rng = np.random.default_rng(13)
    for i in range(40):
        st, modes, vt = _random_case(rng, 1 + i % 2)
        W = st.W * float(rng.uniform(0.2, 5.0)) + 0.1 * np.eye(3)  # another SPD inverse damping
        rows = tuple(tuple(r) for r in W.tolist())
        if not _posed(st, modes, vt, W_rows=rows):
            continue
        qp = build_nominal_qp_floats(st, modes, vt, push=0.5, W_rows=rows)  # type: ignore[arg-type]
        pa = nominal_parts(st, modes, vt, push=0.5, W_rows=rows)  # type: ignore[arg-type]
        expect = [(k, kind) for k, m in enumerate(modes) for kind in (("n", "t") if SLIDING_SENSE[m] == 0 else ("n",))]
        assert [(c.s, c.k, c.kind, c.index) for c in qp.columns] == [(0, k, kind, 3 + j)
                                                                    for j, (k, kind) in enumerate(expect)]
        assert qp.command_map is not None
        np.testing.assert_array_equal(qp.command_map[:, :3], np.eye(3))
        for j, G in enumerate(_columns(st, modes)):
            np.testing.assert_allclose(-qp.command_map[:, 3 + j], W @ G, rtol=0, atol=1e-12)
            np.testing.assert_allclose(pa.WG[j], W @ G, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(qp.velocity_maps[0], np.eye(3, qp.n))


def test_residual_scale_is_the_largest_linear_coefficient() -> None:
    """The scale the KKT residuals are judged against is CommandQP's max(|q|_inf, |h|_inf) (h = 0 here), also when
    every entry of q is negative (v_t > 0, positive targets)."""
    rng = np.random.default_rng(17)
    for i in range(40):
        st, modes, _ = _random_case(rng, 1 + i % 2)
        vt = tuple(float(x) for x in rng.uniform(0.1, 2.0, size=3))
        if not _posed(st, modes, vt):  # type: ignore[arg-type]
            continue
        qp = build_nominal_qp_floats(st, modes, vt, push=0.5)  # type: ignore[arg-type]
        fresh = CommandQP(qp.P, qp.q, qp.G, qp.h, qp.A, qp.b, qp.columns, qp.velocity_maps, qp.targets)
        assert qp.scale == fresh.scale == float(np.abs(qp.q).max())
        assert nominal_parts(st, modes, vt, push=0.5).scale == fresh.scale  # type: ignore[arg-type]


def test_stacked_buffer_gives_the_stationarity_gradient_in_one_product() -> None:
    """nominal_parts' PCq is [P; C; q'] with P, C and q views of it: [x; lam; 1] @ PCq = P x + q + C' lam."""
    rng = np.random.default_rng(19)
    for i in range(20):
        st, modes, vt = _random_case(rng, 1 + i % 2)
        if not _posed(st, modes, vt):
            continue
        pa = nominal_parts(st, modes, vt, push=0.5)
        n = pa.P.shape[0]
        assert pa.PCq.shape == (n + pa.C.shape[0] + 1, n)
        for arr in (pa.P, pa.C, pa.q):
            assert np.shares_memory(arr, pa.PCq)
        x, lam = rng.normal(size=n), rng.normal(size=pa.C.shape[0])
        np.testing.assert_allclose(np.concatenate((x, lam, [1.0])) @ pa.PCq, pa.P @ x + pa.q + pa.C.T @ lam,
                                   rtol=1e-12, atol=1e-12)


def test_daqps_solution_is_optimal_and_its_command_balances_the_reactions() -> None:
    """The daqp solution of the stacked nominal QP satisfies the optimality conditions (feasibility, stationarity with
    its multipliers, dual signs, complementarity), and its command v_c balances the contact forces at v_o:
    B (v_c - v_o) + G lam = 0 (quasi-static, eq. 5), with lam_n >= 0 and |lam_t| <= mu lam_n."""
    import daqp

    rng = np.random.default_rng(23)
    solved = 0
    for i in range(60):
        st, modes, vt = _random_case(rng, 1 + i % 2)
        if not _posed(st, modes, vt):
            continue
        qp = build_nominal_qp_floats(st, modes, vt, push=0.5)
        C, bu, bl, sense = qp.stacked
        y, _, flag, info = daqp.solve(qp.P, qp.q, C, bu, bl, sense)
        if flag != 1:
            continue
        lam_c = np.asarray(info["lam"])
        mi = qp.G.shape[0]
        sc = max(1.0, float(np.abs(y).max()), float(np.abs(lam_c).max()))
        assert (qp.G @ y - qp.h).max(initial=0.0) <= 1e-9 * sc
        assert np.abs(qp.A @ y - qp.b).max(initial=0.0) <= 1e-9 * sc
        np.testing.assert_allclose(qp.P @ y + qp.q + C.T @ lam_c, 0.0, atol=1e-9 * sc)
        assert lam_c[:mi].min(initial=0.0) >= -1e-9 * sc
        assert abs(lam_c[:mi] @ (qp.G @ y - qp.h)) <= 1e-9 * sc * sc
        v_o, lam = y[:3], y[3:]
        v_c = qp.command(y)
        G = np.array(_columns(st, modes)).T
        np.testing.assert_allclose(st.damping @ (v_c - v_o) + G @ lam, 0.0, atol=1e-9 * sc)
        j = 0
        for g, m in zip(st.contacts, modes, strict=True):
            assert lam[j] >= -1e-9 * sc
            if SLIDING_SENSE[m] == 0:
                assert abs(lam[j + 1]) <= g.mu * lam[j] + 1e-9 * sc
                j += 2
            else:
                assert SLIDING_SENSE[m] * (g.v_f @ v_o) >= -1e-9 * sc
                j += 1
        solved += 1
    assert solved >= 30


def test_targets_split_the_target_reaction_with_the_pushed_magnitude() -> None:
    """For one, two and three sliding contacts (beta = 1 each; a sticking contact's tangential target 0), the targets
    lam*_k reproduce g* = s unit(sum_k d_k / |d_k|) (d_k the cone edge, n' when sticking): sum_k lam*_k d_k = g* and
    |B^-1 g*| = push."""
    rng = np.random.default_rng(29)
    seen = set()
    for i in range(90):
        K = 1 + i % 3
        st = random_state(rng, K)
        modes = _random_modes(rng, K)
        push = float(rng.uniform(0.1, 3.0))
        try:
            tg = nominal_parts(st, modes, (0.0, 0.0, 0.0), push=push).targets
        except IllPosedError:
            continue
        ds = [_edge(g, m) for g, m in zip(st.contacts, modes, strict=True)]
        u = sum(d / np.linalg.norm(d) for d in ds)
        j, g_star = 0, np.zeros(3)
        for d, m in zip(ds, modes, strict=True):
            g_star += tg[j] * d
            if SLIDING_SENSE[m] == 0:
                assert tg[j + 1] == 0.0
                j += 1
            j += 1
        assert j == len(tg)
        size = float(np.linalg.norm(g_star) * np.linalg.norm(u))
        np.testing.assert_allclose(np.cross(g_star, u), 0.0, atol=1e-12 * size)  # g* along sum_k d_k / |d_k|
        assert g_star @ u > 0
        assert np.linalg.norm(st.W @ g_star) == pytest.approx(push, rel=1e-12)
        seen.add(K)
    assert seen == {1, 2, 3}


# --- refusals: one sliding contact not pressed, two never pressed ----------------------------------------------------

# One sliding contact whose generalized normal n' has a zero component i (a table, a wall, a lever arm along the
# normal), and the sense for which its cone edge d = n' - sigma mu v_f has d_i > 0.
_AXIS_CONTACTS = [
    (0, _contact((0.0, 1.0), (-0.7, 1.3), 0.4, 0.8), "slide-"),  # a table: n'_x = 0
    (1, _contact((1.0, 0.0), (1.1, -0.6), 0.5, 0.6), "slide+"),  # a wall: n'_y = 0
    (2, _contact((0.0, 1.0), (0.0, 1.5), 0.7, 0.9), "slide-"),  # the contact point under the reference: n'_q = 0
]


def _inverse_damping_with_cosine(d: np.ndarray, npr: np.ndarray, axis: int, cos: float, s: float) -> np.ndarray:
    """An SPD ``W`` of size ``s`` with ``W d = w = s (e_axis + c n'/|n'|)``, whose cosine with ``n'`` is ``cos``
    (``e_axis`` is orthogonal to ``n'``): ``W = w w' / (d . w) + s (I - d d' / |d|^2)``."""
    c = cos / math.sqrt(1.0 - cos * cos)
    w = s * (np.eye(3)[axis] + c * npr / np.linalg.norm(npr))
    assert d @ w > 0
    return np.outer(w, w) / (d @ w) + s * (np.eye(3) - np.outer(d, d) / (d @ d))


@pytest.mark.parametrize(("axis", "contact", "mode"), _AXIS_CONTACTS)
@pytest.mark.parametrize("s", [1e-6, 1.0, 1e6])
def test_one_sliding_contact_is_refused_exactly_when_its_reaction_does_not_press_it(
        axis: int, contact: ContactGeometry, mode: str, s: float) -> None:
    """The free motion's normal speed under the reaction along the cone edge d is -lam n'^T B^-1 d: the QP of one
    sliding contact is refused (naming the contact and its mode) when n'^T B^-1 d <= PRESS_TOL |n'| |B^-1 d|, at
    cosines just below and above PRESS_TOL and far from it, at every scale of B^-1 and with exact zeros in n'."""
    assert contact.n_prime[axis] == 0.0
    d = _edge(contact, mode)
    for cos in (-1e-3, 0.0, 0.5 * PRESS_TOL, 2.0 * PRESS_TOL, 1e-3):
        W = _inverse_damping_with_cosine(d, contact.n_prime, axis, cos, s)
        st = _state((contact,), W)
        Wd = W @ d
        ratio = float(contact.n_prime @ Wd) / (np.linalg.norm(contact.n_prime) * np.linalg.norm(Wd))
        assert ratio == pytest.approx(cos, rel=1e-3, abs=1e-15)  # the construction (independently of the code)
        if cos <= PRESS_TOL:
            with pytest.raises(IllPosedError, match=re.escape(f"contact 0: sliding {mode} is ill-posed")):
                nominal_parts(st, (mode,), (0.0, 0.0, 0.0), push=0.5)
        else:
            pa = nominal_parts(st, (mode,), (0.0, 0.0, 0.0), push=0.5)
            np.testing.assert_allclose(pa.WG[0], Wd, rtol=1e-12, atol=1e-12 * s)


def test_the_press_threshold_is_inclusive() -> None:
    """A reaction exactly at the relative tolerance, n'^T B^-1 d = PRESS_TOL |n'| |B^-1 d| in floating point, is
    refused; at twice it, accepted (n' = (0, 1, 0), d = (1, 1, 0), B^-1 = diag(1, t, 1))."""
    g = _contact((0.0, 1.0), (0.0, 0.0), 0.5, 1.0)
    d = _edge(g, "slide-")
    np.testing.assert_array_equal(d, [1.0, 1.0, 0.0])
    st = _state((g,), np.diag([1.0, PRESS_TOL, 1.0]))
    Wd = st.W @ d
    assert g.n_prime @ Wd == PRESS_TOL * math.sqrt((g.n_prime @ g.n_prime) * (Wd @ Wd))
    with pytest.raises(IllPosedError, match="contact 0: sliding slide- is ill-posed"):
        nominal_parts(st, ("slide-",), (1.0, 0.0, 0.0), push=0.5)
    nominal_parts(_state((g,), np.diag([1.0, 2.0 * PRESS_TOL, 1.0])), ("slide-",), (1.0, 0.0, 0.0), push=0.5)


def _lever_pair(mu: float) -> ContactState:
    """Two points of one object on a table, far from its reference point: n'_0 = (0, 1, 3), v_f_0 = (1, 0, 3),
    n'_1 = (0, 1, 3), v_f_1 = (1, 0, 2.5) (rho = 1), B = I."""
    return _state((_contact((0.0, 1.0), (-3.0, 3.0), 1.0, mu), _contact((0.0, 1.0), (-3.0, 2.5), 1.0, mu)),
                  np.eye(3))


def test_two_sliding_contacts_are_refused_as_a_pair_only_when_no_split_presses_either() -> None:
    """Sliding toward +x (v_t = (1, 0, 0), both slide+), the mode matrix M_ij = n'_i^T B^-1 d_j is
    [[10 - 9 mu, 10 - 7.5 mu], [10 - 9 mu, 10 - 7.5 mu]]: for mu = 2 every entry is negative, so the free motion
    separates from both contacts whatever the split and the QP is refused; for mu = 1.2 one entry is positive and it is
    posed. The same with a sticking contact in place of either sliding one is never refused as a pair."""
    v = (1.0, 0.0, 0.0)
    for mu, refused in ((2.0, True), (1.2, False)):
        st = _lever_pair(mu)
        M = [[float(gi.n_prime @ st.W @ _edge(gj, "slide+")) for gj in st.contacts] for gi in st.contacts]
        assert (max(max(r) for r in M) < 0) == refused
        if refused:
            with pytest.raises(IllPosedError, match="ill-posed as a pair"):
                nominal_parts(st, ("slide+", "slide+"), v, push=0.5)
        else:
            nominal_parts(st, ("slide+", "slide+"), v, push=0.5)
        nominal_parts(st, ("stick", "slide+"), v, push=0.5)
        nominal_parts(st, ("slide+", "stick"), v, push=0.5)


def test_a_sticking_contact_beside_a_sliding_one_is_not_refused_as_a_pair() -> None:
    """The pair refusal is for two sliding contacts: a sticking contact on a table beside a sliding one on a wall is
    posed even when B^-1 (condition 1e14) makes every n'_i^T B^-1 g_j of the sticking contact's columns
    g = (n'_0, v_f_0) non-positive at the relative tolerance (n'_0^T B^-1 n'_0 = 1e-14 > 0: it is pressed)."""
    rho = 0.5
    stick, slide = _contact((0.0, 1.0), (0.0, 1.0), rho, 0.5), _contact((1.0, 0.0), (1.0, 0.0), rho, 0.5)
    a = -2.0 * rho
    Q = np.array([[1.0, 0.0, a], [0.0, 0.0, 0.0], [a, 0.0, a * a + 1.0]])
    n0 = stick.n_prime
    W = Q + 1e-14 * np.outer(n0, n0) / (n0 @ n0)
    assert np.linalg.eigvalsh(W).min() > 0
    st = _state((stick, slide), W)
    cols = [W @ n0, W @ stick.v_f]
    M = [[float(g.n_prime @ c) for c in cols] for g in st.contacts]
    scale = max(np.linalg.norm(g.n_prime) * np.linalg.norm(c) for g in st.contacts for c in cols)
    assert max(max(r) for r in M) <= PRESS_TOL * scale and M[0][0] > 0
    for mode in ("slide+", "slide-"):
        pa = nominal_parts(st, ("stick", mode), (0.0, 0.0, 0.0), push=0.5)
        assert len(pa.targets) == 3
