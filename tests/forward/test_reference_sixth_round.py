"""The reference forward model's force and velocity families against independent LPs (scipy's HiGHS), sixth round."""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Iterator

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import linprog

from synth.forward.assignments import _Family
from synth.forward.reference import ForwardModel
from synth.forward.results import GROUP_FACTOR, SEP, SLIDE_NEG, SLIDE_POS, STICK
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose

from .states import box_state, channel_state, degenerate_state, lever_state, random_state, wedge_state

Array = NDArray[np.float64]


# ---------------------------------------------------------------------------------------------
# Independent LPs
# ---------------------------------------------------------------------------------------------


def lp_ranges(A_eq: Array, b_eq: Array, A_ub: Array, b_ub: Array,
              bounds: list[tuple[float | None, float | None]]) -> tuple[Array, Array] | None | str:
    """Ranges of every variable over ``{x : A_eq x = b_eq, A_ub x <= b_ub, bounds}`` by HiGHS (``None`` if empty,
    ``"unknown"`` when HiGHS contradicts itself on a near-degenerate set)."""
    n = A_eq.shape[1]
    kw = {"A_eq": A_eq, "b_eq": b_eq, "A_ub": A_ub if A_ub.size else None, "b_ub": b_ub if A_ub.size else None,
          "bounds": bounds, "method": "highs"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        feas = linprog(np.zeros(n), **kw)  # type: ignore[arg-type]
        if feas.status == 2:
            return None
        if feas.status != 0:
            return "unknown"
        lo, hi = np.empty(n), np.empty(n)
        for j in range(n):
            for sense in (1.0, -1.0):
                c = np.zeros(n)
                c[j] = sense
                r = linprog(c, **kw)  # type: ignore[arg-type]
                if r.status not in (0, 3):
                    return "unknown"
                val = -sense * math.inf if r.status == 3 else sense * float(r.fun)
                if sense > 0:
                    lo[j] = val
                else:
                    hi[j] = val
    return lo, hi


def coulomb_rows(st: ContactState, modes: tuple[int, ...], nv: int) -> tuple[list[Array], list[Array],
                                                                              list[tuple[float | None, float | None]]]:
    """Coulomb's law of each contact in its mode, on variables ``[v (nv of them), lam_n (K), lam_t (K)]``: equality
    rows, ``<= 0`` rows and bounds (separate: no force; stick: ``|lam_t| <= mu lam_n``; slide: ``lam_t = -+ mu lam_n``
    opposing the slip)."""
    K = len(modes)
    eq: list[Array] = []
    ub: list[Array] = []
    bounds: list[tuple[float | None, float | None]] = [(None, None)] * nv + [(0.0, None)] * K + [(None, None)] * K
    for k, ck in enumerate(modes):
        mu = float(st.mu[k])
        if ck == SEP:
            bounds[nv + k] = bounds[nv + K + k] = (0.0, 0.0)
            continue
        row = np.zeros(nv + 2 * K)
        if ck == STICK:
            row[nv + k], row[nv + K + k] = -mu, 1.0
            ub.append(row.copy())
            row[nv + K + k] = -1.0
            ub.append(row)
        else:
            row[nv + k], row[nv + K + k] = (mu if ck == SLIDE_POS else -mu), 1.0
            eq.append(row)
    return eq, ub, bounds


def lp_force_family(st: ContactState, V: Array, vh: Array,
                    modes: tuple[int, ...]) -> tuple[Array, Array] | None | str:
    """Ranges of ``lam = [lam_n, lam_t]`` over every force obeying Coulomb's law in ``modes`` with
    ``N lam_n + F lam_t = B_hat (V - vh)`` (scaled units, ``B_hat = B / max diag B``)."""
    K = len(modes)
    B = np.asarray(st.damping, dtype=float)
    g = B / float(np.max(np.diag(B))) @ (V - vh)
    eq, ub, bounds = coulomb_rows(st, modes, 0)
    A_eq = np.vstack([np.hstack([st.N, st.F])] + [r[None, :] for r in eq])
    b_eq = np.concatenate([g, np.zeros(len(eq))])
    A_ub = np.array(ub).reshape(len(ub), 2 * K)
    return lp_ranges(A_eq, b_eq, A_ub, np.zeros(len(ub)), bounds)


# ---------------------------------------------------------------------------------------------
# Velocities with clear-cut modes
# ---------------------------------------------------------------------------------------------


def unit_rows(st: ContactState) -> tuple[Array, Array]:
    return st.N / np.linalg.norm(st.N, axis=0), st.F / np.linalg.norm(st.F, axis=0)


def clear_modes(st: ContactState, V: Array) -> tuple[int, ...] | None:
    """Each contact's mode implied by ``V`` when it is clear-cut (gap and slip 0 to rounding or far from it)."""
    nh, fh = unit_rows(st)
    out = []
    for k in range(nh.shape[1]):
        gap, slip = float(nh[:, k] @ V), float(fh[:, k] @ V)
        if gap > 1e-4:
            out.append(SEP)
        elif abs(gap) > 1e-13:
            return None
        elif abs(slip) <= 1e-13:
            out.append(STICK)
        elif abs(slip) > 1e-4:
            out.append(SLIDE_POS if slip > 0 else SLIDE_NEG)
        else:
            return None
    return tuple(out)


def force_cases(st: ContactState, rng: np.random.Generator, n: int) -> Iterator[tuple[Array, Array, tuple[int, ...]]]:
    """``(V, vh, modes)``: velocities that touch up to two contacts (sticking or sliding) and leave the others, or
    touch all (at rest), each with a unit command for which a force obeying Coulomb's law balances (drawn in the
    cones) and with a random unit command; ``n`` of the touching patterns, drawn at random."""
    K = st.N.shape[1]
    nh, fh = unit_rows(st)
    B = np.asarray(st.damping, dtype=float)
    Bh = B / float(np.max(np.diag(B)))
    patterns = [(t, s) for size in (1, 2) for t in itertools.combinations(range(K), size)
                for s in ([(), t] if size == 1 else [()])]
    picked = [patterns[i] for i in rng.permutation(len(patterns))[:n - 1]] + [(tuple(range(K)), ())]
    for touch, stick in picked:
        R = np.vstack([nh[:, list(touch)].T, fh[:, list(stick)].T])
        _, S, Vt = np.linalg.svd(R)
        r = int(np.sum(S > 1e-9))
        V = Vt[r:].T @ rng.normal(size=3 - r)
        modes = clear_modes(st, V)
        if modes is None:
            continue
        lam_n = np.where(np.array(modes) == SEP, 0.0, rng.uniform(0.2, 1.0, size=K))
        lam_t = np.zeros(K)
        for k, ck in enumerate(modes):
            mu = float(st.mu[k])
            if ck == STICK:
                lam_t[k] = rng.uniform(-mu, mu) * lam_n[k]
            elif ck != SEP:
                lam_t[k] = (-mu if ck == SLIDE_POS else mu) * lam_n[k]
        vh = V - np.linalg.solve(Bh, st.N @ lam_n + st.F @ lam_t)
        s = float(np.linalg.norm(vh))
        yield V / s, vh / s, modes
        u = rng.normal(size=3)
        yield V / s, u / np.linalg.norm(u), modes


def check_force_family(m: ForwardModel, st: ContactState, V: Array, vh: Array, modes: tuple[int, ...]) -> str:
    """``_force_family(V, vh)`` is the LP's set: empty together; else a balancing force obeying Coulomb's law in
    ``modes``, with the LP's ranges (or no ranges when the LP's set is a point). Returns which of the three."""
    K = m.K
    ref = lp_force_family(st, V, vh, modes)
    got = m._force_family(V, vh)
    if isinstance(ref, str):
        return ref
    if ref is None:
        assert got is None
        return "empty"
    assert got is not None
    lam, rng = got
    assert lam.shape == (2 * K,)
    ln, lt = lam[:K], lam[K:]
    g = m.Bh @ (V - vh)
    sf = max(1.0, float(np.max(np.abs(lam))), float(np.linalg.norm(g)))
    assert np.abs(st.N @ ln + st.F @ lt - g).max() <= 1e-8 * sf
    for k, ck in enumerate(modes):
        mu = float(st.mu[k])
        if ck == SEP:
            assert abs(ln[k]) <= 1e-12 * sf and abs(lt[k]) <= 1e-12 * sf
            continue
        assert ln[k] >= -1e-9 * sf
        if ck == STICK:
            assert abs(lt[k]) <= mu * ln[k] + 1e-9 * sf
        else:
            assert abs(lt[k] - (-mu if ck == SLIDE_POS else mu) * ln[k]) <= 1e-9 * sf
    lo, hi = ref
    fin = np.isfinite(lo) & np.isfinite(hi)
    if rng is None:
        assert np.all(fin) and float(np.max(hi - lo)) <= 1e-6 * sf
        return "point"
    glo, ghi = rng
    for a, b in ((glo, lo), (ghi, hi)):
        f = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), f)
        assert np.all(np.abs(a[f] - b[f]) <= 1e-6 * sf), (a, b)
    return "ranged"


def family_state(name: str, seed: int) -> ContactState:
    """The box flat on its table, the wedge, the lever, or a random, degenerate or box-in-a-channel state."""
    if name == "box":
        return box_state(0.3)
    if name == "wedge":
        return wedge_state(0.5)
    if name == "lever":
        return lever_state(1.5)
    rng = np.random.default_rng(seed)
    K = 1 + seed % 4
    if name == "random":
        return random_state(rng, K)
    return (degenerate_state if name == "degenerate" else channel_state)(rng, K)


FAMILY_STATES = [("box", 0), ("wedge", 0), ("lever", 0), ("random", 0), ("random", 1), ("random", 2), ("random", 3),
                 ("degenerate", 1), ("degenerate", 6), ("degenerate", 3), ("channel", 2), ("channel", 3)]


# ---------------------------------------------------------------------------------------------
# Force families
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "seed"), FAMILY_STATES)
def test_force_family_at_a_velocity_is_the_set_of_balancing_coulomb_forces(name: str, seed: int) -> None:
    """At velocities touching some contacts (sticking or sliding either way) and leaving others, the forces found
    balance ``B (V - v_c)``, obey Coulomb's law in the modes ``V`` implies, and range as an LP over that set ranges;
    none are found exactly when the LP's set is empty."""
    st = family_state(name, seed)
    m = ForwardModel(st)
    seen = [check_force_family(m, st, V, vh, modes) for V, vh, modes in force_cases(st, np.random.default_rng(seed), 9)]
    assert len(seen) - seen.count("unknown") >= 4, seen


def one_state(contacts: list[tuple[float, tuple[float, float], float]], B: Array, rho: float = 1.0) -> ContactState:
    """Contacts given as ``(normal angle, lever arm r = (x, y) - c, mu)``, the reference point at the origin."""
    cs = []
    for ang, arm, mu in contacts:
        n = np.array([math.cos(ang), math.sin(ang)])
        r = np.array(arm, dtype=float)
        cs.append(ContactGeometry("B", n, ang, 0.0, 0.0, -r, r, 0.5, 1.0, rho, mu))
    return ContactState(tuple(cs), B, Pose(0.0, 0.0, 0.0), rho)


@pytest.mark.parametrize("tol", [1e-9, 1e-6])
@pytest.mark.parametrize(("r", "balances"), [(9.5, True), (10.5, False)])
def test_an_all_separating_velocity_balances_within_ten_tol_of_the_scaled_command(tol: float, r: float,
                                                                                 balances: bool) -> None:
    """With every contact left, no force acts: ``V`` is a solution (zero forces) when ``|B_hat (V - vh)|`` is within
    ``10 tol max(1, |B_hat (V - vh)|)`` and none beyond (both sides of the threshold)."""
    st = box_state(0.3)
    m = ForwardModel(st, tol=tol)
    V = np.array([0.0, 1.0, 0.0])  # straight up, off the table
    w = np.array([0.6, 0.0, 0.8])
    got = m._force_family(V, V - r * tol * w)
    if balances:
        assert got is not None
        lam, rng = got
        assert lam.shape == (4,) and np.all(lam == 0.0) and rng is None
    else:
        assert got is None


def test_an_all_separating_velocity_balances_for_any_residual_when_ten_tol_reaches_one() -> None:
    """For ``tol >= 0.1`` the relative balance test ``|g| <= 10 tol max(1, |g|)`` holds for any residual: a velocity
    leaving every contact at three times the command is a solution without forces."""
    m = ForwardModel(box_state(0.3), tol=0.2)
    vh = np.array([0.0, 1.0, 0.0])
    got = m._force_family(3.0 * vh, vh)  # |g| = 2
    assert got is not None and np.all(got[0] == 0.0)


def aniso_damping(u: Array) -> Array:
    """A damping matrix whose largest eigenvalue (along ``u``) is 2.5 times its largest diagonal entry."""
    u = u / np.linalg.norm(u)
    return 3.0 * np.outer(u, u) + 0.2 * np.eye(3)


@pytest.mark.parametrize("aniso", [False, True])
@pytest.mark.parametrize(("r", "balances"), [(9.5, True), (10.5, False)])
def test_a_sticking_balance_holds_within_ten_tol_of_the_reaction_size(aniso: bool, r: float, balances: bool) -> None:
    """A contact at rest pushed along its normal, plus a residual ``r tol max(1, |g|)`` out of its force plane: the
    balance holds (forces found) for ``r = 9.5`` and fails for ``r = 10.5``, for a reaction ``|g|`` of 1 (B = I) and
    of about 2.5 (a damping stiff along the normal)."""
    tol = 1e-9
    n_prime = np.array([1.0, 1.0, 1.0])  # n = (1, 1)/sqrt2, r = (0, 1), rho = 1: n' = (1, 1, 1)/sqrt2
    B = aniso_damping(n_prime) if aniso else np.eye(3)
    st = one_state([(math.pi / 4, (0.0, 1.0), 0.5)], B)
    assert np.allclose(st.N[:, 0], n_prime / math.sqrt(2))
    m = ForwardModel(st, tol=tol)
    Bh = m.Bh
    N, F = st.N[:, 0], st.F[:, 0]
    w = np.cross(N, F)
    w /= np.linalg.norm(w)
    g = N / np.linalg.norm(np.linalg.solve(Bh, N))  # the reaction of a unit command
    gs = max(1.0, float(np.linalg.norm(g)))
    assert (gs > 2.4) == aniso
    g = g + r * tol * gs * w
    vh = -np.linalg.solve(Bh, g)  # V = 0: B_hat (0 - vh) = g
    got = m._force_family(np.zeros(3), vh)
    if balances:
        assert got is not None
        assert abs(got[0][0] - float(g @ N) / float(N @ N)) <= 1e-9 and abs(got[0][1]) <= 1e-9
    else:
        assert got is None


def twin_sliders(delta: float) -> ContactState:
    """Two contacts with the same normal (0, 1) and lever arms ``delta`` apart along it: the same ``n'``, friction
    vectors ``delta / rho`` apart, so the sliding columns ``n' - mu v_f`` are nearly parallel."""
    return one_state([(math.pi / 2, (0.4, 0.3), 0.5), (math.pi / 2, (0.4, 0.3 + delta), 0.5)], np.eye(3))


def twin_ratio(st: ContactState) -> float:
    """``S_2 / S_1`` of the two unit sliding columns."""
    H = st.N - st.mu * st.F
    S = np.linalg.svd(H / np.linalg.norm(H, axis=0), compute_uv=False)
    return float(S[1] / S[0])


@pytest.mark.parametrize(("ratio", "split"), [(0.75, True), (1.25, False)])
def test_sliding_columns_within_tol_of_parallel_leave_the_split_of_their_forces_free(ratio: float,
                                                                                     split: bool) -> None:
    """Two contacts sliding along the same line whose unit force columns are within ``tol`` of parallel
    (``S_2 <= tol S_1``) act as one: the split of the normal force between them is a range; beyond ``tol`` the forces
    are unique (both sides of the threshold); either way they balance."""
    tol = 1e-9
    r0 = twin_ratio(twin_sliders(1e-4))
    st = twin_sliders(1e-4 * ratio * tol / r0)
    assert abs(twin_ratio(st) / tol - ratio) <= 0.02
    m = ForwardModel(st, tol=tol)
    V = np.array([1.0, 0.0, 0.0])  # tangent, sliding + at both
    H = st.N - st.mu * st.F
    g = H @ np.array([0.5, 0.5])
    vh = V - g
    s = float(np.linalg.norm(vh))
    got = m._force_family(V / s, vh / s)
    assert got is not None
    lam, rng = got
    assert np.abs(st.N @ lam[:2] + st.F @ lam[2:] - g / s).max() <= 1e-8
    if split:
        assert rng is not None
        total = float(lam[0] + lam[1])
        np.testing.assert_allclose(rng[0][:2], [0.0, 0.0], atol=1e-8)
        np.testing.assert_allclose(rng[1][:2], [total, total], atol=1e-8)
    else:
        assert rng is None


@pytest.mark.parametrize(("depth", "found"), [(0.75, True), (1.25, False)])
def test_a_sliding_contact_accepts_a_normal_force_negative_within_tol(depth: float, found: bool) -> None:
    """A contact sliding with a balance that needs the normal force ``-depth tol`` (forces of unit scale): within the
    tolerance it is taken as zero and the velocity kept, beyond it no admissible force exists."""
    tol = 1e-9
    st = twin_sliders(0.0)
    st = ContactState(st.contacts[:1], st.damping, st.pose, st.rho)
    m = ForwardModel(st, tol=tol)
    V = np.array([1.0, 0.0, 0.0])
    h = st.N[:, 0] - st.mu[0] * st.F[:, 0]
    got = m._force_family(V, V + depth * tol * h)  # g = B (V - vh) = -depth tol h
    if found:
        assert got is not None
        assert abs(got[0][0] + depth * tol) <= 1e-12
    else:
        assert got is None


# ---------------------------------------------------------------------------------------------
# Velocity families
# ---------------------------------------------------------------------------------------------


def lp_assignment(st: ContactState, code: tuple[int, ...], vh: Array) -> tuple[Array, Array] | None | str:
    """Ranges of ``[v_o, lam_n, lam_t]`` over the solutions of the mode assignment ``code`` for the scaled command
    ``vh``: ``B_hat (v_o - vh) = N lam_n + F lam_t``, touching contacts at zero normal speed, sticking ones at zero
    slip, sliding ones slipping in their sense, every force in its cone (separate: none, with a non-negative gap)."""
    K = len(code)
    B = np.asarray(st.damping, dtype=float)
    Bh = B / float(np.max(np.diag(B)))
    nh, fh = unit_rows(st)
    eq, ub, bounds = coulomb_rows(st, code, 3)
    A_eq = [np.hstack([Bh, -st.N, -st.F])]
    b_eq = [Bh @ vh]
    for k, ck in enumerate(code):
        row = np.zeros(3 + 2 * K)
        row[:3] = nh[:, k]
        if ck == SEP:
            ub.append(-row)
            continue
        eq.append(row)
        row = np.zeros(3 + 2 * K)
        row[:3] = fh[:, k]
        if ck == STICK:
            eq.append(row)
        else:
            ub.append(-row if ck == SLIDE_POS else row)
    A = np.vstack(A_eq + [r[None, :] for r in eq])
    b = np.concatenate(b_eq + [np.zeros(len(eq))])
    return lp_ranges(A, b, np.array(ub).reshape(len(ub), 3 + 2 * K), np.zeros(len(ub)), bounds)


def family_commands(st: ContactState, rng: np.random.Generator) -> Iterator[Array]:
    """Unit commands: random, tangent to each contact, along each contact's cone edges pushed in, jamming."""
    B = np.asarray(st.damping, dtype=float)
    K = st.N.shape[1]
    out = [rng.normal(size=3), -np.linalg.solve(B, st.N @ rng.uniform(0.1, 1.0, size=K))]
    for k in range(K):
        n = st.N[:, k]
        v = rng.normal(size=3)
        out.append(v - (n @ v) / (n @ n) * n)
        out.append(-np.linalg.solve(B, n + rng.choice([-1.0, 1.0]) * st.mu[k] * st.F[:, k]))
    for v in out:
        yield v / np.linalg.norm(v)


def check_velocity_family(m: ForwardModel, st: ContactState, i: int, vh: Array) -> str:
    """``_velocity_family(i, vh)`` is the LP's solution set of assignment ``i``: a family with the LP's ranges of
    velocity and forces and a member of it, or the one velocity when the LP pins it. Returns which, or "unknown"."""
    code = m._codes[i]
    K = m.K
    ref = lp_assignment(st, code, vh)
    got = m._velocity_family(i, vh)
    if isinstance(ref, str) or ref is None:
        return "unknown" if got is None or isinstance(ref, str) else "near"
    assert got is not None
    lo, hi = ref
    if not isinstance(got, _Family):
        assert np.all(np.isfinite(lo[:3])) and float(np.max(hi[:3] - lo[:3])) <= 1e-6
        assert np.all(lo[:3] - 1e-6 <= got) and np.all(got <= hi[:3] + 1e-6)
        return "pinned"
    assert float(np.max(hi[:3] - lo[:3])) > 1e-6
    sf = max(1.0, float(np.max(np.abs(np.where(np.isfinite(lo), lo, 0.0)))),
             float(np.max(np.abs(np.where(np.isfinite(hi), hi, 0.0)))))
    for a, b in ((got.lo, lo), (got.hi, hi)):
        f = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), f)
        assert np.all(np.abs(a[f] - b[f]) <= 1e-6 * sf), (code, a, b)
    x = np.concatenate([got.v, got.lam])
    assert np.all(lo - 1e-6 * sf <= x) and np.all(x <= hi + 1e-6 * sf)
    assert np.abs(m.Bh @ (got.v - vh) - st.N @ got.lam[:K] - st.F @ got.lam[K:]).max() <= 1e-8 * sf
    return "family"


VFAM_SEEDS = [3, 7, 11, 35]


def vfam_checks(m: ForwardModel, st: ContactState, cmds: list[Array]) -> list[tuple[tuple[int, ...], str]]:
    """Check the velocity families of the assignments whose velocity is not unique and whose tests the commands
    pass: up to six families of distinct assignments, two pinned velocities, one empty polytope (the LPs are slow)."""
    picked: dict[str, list[tuple[int, Array]]] = {"family": [], "pinned": [], "none": []}
    codes: set[tuple[int, ...]] = set()
    for vh in cmds:
        Y = m.Big @ vh
        ok = np.all(Y[:, m.nout:] >= m.thr, axis=1)
        for i in np.flatnonzero(ok & np.array(m.vfam)).tolist():
            got = m._velocity_family(i, vh)
            kind = "family" if isinstance(got, _Family) else "none" if got is None else "pinned"
            if kind == "family" and m._codes[i] in codes:
                continue
            if len(picked[kind]) < {"family": 6, "pinned": 2, "none": 1}[kind]:
                picked[kind].append((i, vh))
                codes.add(m._codes[i])
    return [(m._codes[i], check_velocity_family(m, st, i, vh)) for v in picked.values() for i, vh in v]


@pytest.mark.parametrize("seed", VFAM_SEEDS)
def test_velocity_family_is_the_solution_polytope_of_its_assignment(seed: int) -> None:
    """For assignments whose velocity is not unique and whose tests a command passes (a box in a channel, four
    contacts), the velocity family is the LP's set of solutions of that assignment (velocity and force ranges, a
    member that balances), or its one velocity when the LP pins it."""
    st = family_state("channel", seed)
    m = ForwardModel(st)
    seen = vfam_checks(m, st, list(family_commands(st, np.random.default_rng(seed))))
    assert sum(k == "family" for _, k in seen) >= 3, seen


def test_lever_sliding_family_is_the_solution_polytope_of_its_assignment() -> None:
    """The lever at ``mu = 10/9`` commanded along the table: its sliding velocities form the LP's segment."""
    st = lever_state(10 / 9)
    m = ForwardModel(st)
    seen = vfam_checks(m, st, [np.array([1.0, 0.0, 0.0]), np.array([0.6, 0.0, 0.0]) + 0.8 * np.array([0, -3, 1]) /
                               math.sqrt(10)])
    assert ((SLIDE_POS,), "family") in seen, seen


def lever_command(slip: float) -> Array:
    """A unit command along the lever's table (``n'.v = 0``, ``n' = (0, 1, 3)``) with unit-row slip
    ``v_f_hat . v = slip`` (``v_f = (1, 0, 3)``): ``t_r = (-3, -3, 1)`` (no slip) plus a little of the slip
    direction ``(10, -3, 1)``."""
    t, d = np.array([-3.0, -3.0, 1.0]) / math.sqrt(19), np.array([10.0, -3.0, 1.0])
    d = d / float(d @ np.array([1.0, 0.0, 3.0]) / math.sqrt(10))  # unit-row slip 1
    v = t + slip * d
    for _ in range(3):  # normalize, then restore the slip of the unit vector
        v = v / np.linalg.norm(v)
        v = v + (slip - float(v @ np.array([1.0, 0.0, 3.0])) / math.sqrt(10)) * d
    return v


def lever_slide(slip: float) -> tuple[ForwardModel, int, Array]:
    st = lever_state(10 / 9)
    m = ForwardModel(st)
    vh = lever_command(slip)
    assert abs(float(np.linalg.norm(vh)) - 1.0) <= 1e-12 and abs(float(vh @ st.N[:, 0])) <= 1e-15
    return m, m._codes.index((SLIDE_POS,)), vh


@pytest.mark.parametrize(("width", "family"), [(0.5, False), (1.5, True)])
def test_a_sliding_segment_shorter_than_the_grouping_tolerance_is_one_velocity(width: float, family: bool) -> None:
    """The lever's sliding segment ``v_c + lam e``, ``0 <= lam <= 9 slip / 19`` (``e = n' - 10/9 v_f``, slip ``v_f .
    v_c``) spans ``10 slip / 19`` in its widest coordinate: a family when wider than ``GROUP_FACTOR tol``, one
    velocity (the command's own, up to the segment) when narrower (both sides of the threshold)."""
    tol = 1e-9
    w = width * GROUP_FACTOR * tol
    slip = w * 19 / 10 / math.sqrt(10)  # the unit-row slip of v_f . v_c = 19 w / 10
    m, i, vh = lever_slide(slip)
    got = m._velocity_family(i, vh)
    if family:
        assert isinstance(got, _Family)
        assert abs(float(np.max(got.hi[:3] - got.lo[:3])) - w) <= 1e-3 * w
    else:
        assert isinstance(got, np.ndarray) and np.abs(got - vh).max() <= w


@pytest.mark.parametrize(("slip", "kept"), [(-1.3, True), (-2.0, False)])
def test_a_sliding_family_slipping_back_within_tol_is_kept(slip: float, kept: bool) -> None:
    """A command slipping back by ``|slip| tol`` (unit row): the segment's ends ``lam >= -tol`` (normal force) and
    ``slip - 19/(9 sqrt10) lam >= -tol`` (unit-row slip) meet for ``slip >= -(1 + 19/(9 sqrt10)) tol = -1.67 tol``:
    the one velocity is kept at ``-1.3 tol``, and at ``-2 tol`` the assignment has no solution."""
    m, i, vh = lever_slide(slip * 1e-9)
    got = m._velocity_family(i, vh)
    if kept:
        assert isinstance(got, np.ndarray) and np.abs(got - vh).max() <= 1e-8
    else:
        assert got is None
