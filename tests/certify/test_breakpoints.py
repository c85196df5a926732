"""The exact friction breakpoints (synth.certify.breakpoints): every change of the forward model's solution set along
mu lies at a returned breakpoint, every returned breakpoint is a root of a mode condition (evaluated by Cramer's rule
with replaced columns, not by the module's adjugate), and the polynomial root finder and the adjugate on cases with
known answers."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from synth.certify.breakpoints import _adjugate, _roots_in, mu_breakpoints
from synth.forward import predict
from tests.forward.states import polygon_state, random_state, wedge_state

DEG = 4
NODES = np.cos(np.pi * (np.arange(2 * DEG + 1) + 0.5) / (2 * DEG + 1))  # Chebyshev points of [-1, 1]


def _at_mu(state, mu):
    return replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts))


def _outcome(state, v_c, mu):
    p = predict(_at_mu(state, mu), v_c)
    return p.status, tuple(sorted(tuple(s.modes) for s in p.solutions))


def _states(seed, n):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        K = 1 + i % 2
        st = random_state(rng, K) if i % 3 else polygon_state(rng, K)
        out.append((st, rng.normal(size=3)))
    return out


@pytest.mark.parametrize("seed, n_states, n_mu", [(1, 12, 600), pytest.param(2, 24, 1500, marks=pytest.mark.slow)])
def test_every_change_of_the_outcome_along_mu_lies_at_a_breakpoint(seed, n_states, n_mu):
    """On random one- and two-contact states and commands, scanning mu over [0, mu_max] with the forward model,
    every pair of neighbouring points with different solution sets brackets a returned breakpoint."""
    changes = 0
    for state, v_c in _states(seed, n_states):
        mu_max = 1.6
        bps = np.array(mu_breakpoints(state, v_c, mu_max))
        assert np.all(np.diff(bps) > 0) and np.all((bps >= 0) & (bps <= mu_max))
        grid = np.linspace(0.0, mu_max, n_mu)
        prev = _outcome(state, v_c, grid[0])
        for a, b in itertools.pairwise(grid):
            cur = _outcome(state, v_c, b)
            if cur != prev:
                changes += 1
                assert np.any((bps >= a - 1e-9) & (bps <= b + 1e-9)), (a, b, prev, cur, bps)
            prev = cur
    assert changes >= 5  # the scan saw changes to bracket


def _conditions(state, v_c, mu):
    """Every mode condition's polynomial value at ``mu`` (det M, and det M times each sign-tested quantity of each
    assignment with 1..3 force variables; the jam cone's facet determinants), by Cramer's rule with replaced
    columns, each divided by the largest value it takes over [0, 2] (so that a root reads as ~0)."""
    W, B = state.W, state.damping
    vs = v_c / float(np.max(np.abs(v_c)))
    N = [np.array(g.scalars.n_prime) for g in state.contacts]
    F = [np.array(g.scalars.v_f) for g in state.contacts]
    K = len(N)
    out = []
    for codes in itertools.product(range(4), repeat=K):  # separate, stick, slide+, slide-
        m = sum(2 if c == 1 else 1 if c else 0 for c in codes)
        if not 1 <= m <= 3:
            continue
        R = np.array([N[k] for k in range(K) if codes[k]] + [F[k] for k in range(K) if codes[k] == 1])
        cols = []
        for k, c in enumerate(codes):
            cols += [N[k], F[k]] if c == 1 else [N[k] - mu * F[k]] if c == 2 else [N[k] + mu * F[k]] if c == 3 else []
        C = np.array(cols).T
        M = R @ W @ C
        rhs = -(R @ vs)
        d = float(np.linalg.det(M))
        dz = np.array([np.linalg.det(np.column_stack([rhs if i == j else M[:, i] for i in range(m)]))
                       for j in range(m)])
        v_det = d * vs + W @ C @ dz
        vals = [d]
        j = 0
        for k, c in enumerate(codes):
            if c == 0:
                vals.append(float(N[k] @ v_det))
            elif c == 1:
                vals += [dz[j], mu * dz[j] - dz[j + 1], mu * dz[j] + dz[j + 1]]
                j += 2
            else:
                vals += [dz[j], float(F[k] @ v_det)]
                j += 1
        out += vals
    if K == 2:
        Bv = B @ vs
        for (ka, sa), (kb, sb) in itertools.combinations([(k, s) for k in range(K) for s in (1.0, -1.0)], 2):
            out.append(float(np.linalg.det(np.array([N[ka] + sa * mu * F[ka], N[kb] + sb * mu * F[kb], Bv]))))
    return np.array(out)


@pytest.mark.parametrize("seed", [3, 4])
def test_every_breakpoint_of_one_contact_is_a_root_of_a_mode_condition(seed):
    """On 24 random one-contact states and commands, at each returned breakpoint some mode condition's polynomial
    (computed independently, by Cramer's rule) vanishes, to 1e-6 of its size over the range: no breakpoint is
    invented. (With two contacts some conditions vanish identically and their round-off has roots anywhere: the
    module keeps those on purpose, an extra breakpoint only costs one forward-model call.)"""
    grid = np.linspace(0.0, 2.0, 41)
    for state, v_c in [sv for sv in _states(seed, 48) if len(sv[0].contacts) == 1]:
        scale = np.max(np.abs(np.array([_conditions(state, v_c, m) for m in grid])), axis=0)
        live = scale > 0
        for bp in mu_breakpoints(state, v_c, 2.0):
            rel = np.abs(_conditions(state, v_c, bp)[live]) / scale[live]
            assert rel.min() <= 1e-6, (bp, rel.min())


def _values(poly_roots, lo=-1.0, hi=1.0, lead=1.0):
    """Values at the nodes of ``lead * prod (x - r)`` with x in [lo, hi] mapped from the nodes."""
    x = lo + (hi - lo) * (NODES + 1.0) / 2.0
    return lead * np.prod([x - r for r in poly_roots], axis=0) if poly_roots else lead * np.ones_like(x)


@pytest.mark.parametrize("roots", [[0.25], [0.1, 0.8], [0.05, 0.5, 0.95], [0.2, 0.3, 0.6, 0.9]])
@pytest.mark.parametrize("lo, hi", [(0.0, 1.0), (0.0, 1e-6), (2.0, 2e6)])
def test_the_roots_of_a_polynomial_through_chebyshev_values_are_found(roots, lo, hi):
    """A polynomial with simple real roots inside the interval, known only by its values at the nodes, gives back
    exactly those roots (to 1e-9 of the interval), at every scale of the interval."""
    rs = [lo + r * (hi - lo) for r in roots]
    got = sorted(_roots_in(_values(rs, lo, hi, lead=1e-3), NODES, lo, hi, DEG))
    assert got == pytest.approx(rs, abs=1e-9 * (hi - lo))


def test_an_even_polynomial_keeps_its_leading_coefficient():
    """x^2 - 1/4 (Chebyshev coefficients 1/4, 0, 1/2: a zero in the middle) has its roots at +-1/2: only trailing
    coefficients at round-off level are dropped."""
    assert sorted(_roots_in(NODES**2 - 0.25, NODES, -1.0, 1.0, DEG)) == pytest.approx([-0.5, 0.5], abs=1e-12)


@pytest.mark.parametrize("imag, kept", [(5e-8, True), (1.5e-7, False), (3e-7, False)])
def test_a_nearly_real_double_root_is_kept_below_the_imaginary_tolerance(imag, kept):
    """(x - 1/2)^2 + imag^2 has the complex pair 1/2 +- i imag: a breakpoint for imag below 1e-7 (round-off of a
    double root), none above."""
    got = _roots_in((NODES - 0.5) ** 2 + imag**2, NODES, -1.0, 1.0, DEG)
    assert bool(got) == kept
    assert all(abs(r - 0.5) <= 1e-6 for r in got)


def test_complex_roots_and_roots_outside_the_interval_are_not_breakpoints():
    """x^2 + 1 (complex roots) and (x - 3)(x + 2) (real roots outside [-1, 1]) have no root in the interval; the
    complex pair 0.5 +- 1e-3 i is not a root either."""
    x = NODES
    assert _roots_in(x * x + 1.0, NODES, -1.0, 1.0, DEG) == []
    assert _roots_in((x - 3.0) * (x + 2.0), NODES, -1.0, 1.0, DEG) == []
    assert _roots_in((x - 0.5) ** 2 + 1e-6, NODES, -1.0, 1.0, DEG) == []


def test_a_double_root_is_a_breakpoint():
    """(x - 0.3)^2 touches zero without changing sign: still reported (a tangency can change the solution set)."""
    got = _roots_in((NODES - 0.3) ** 2, NODES, -1.0, 1.0, DEG)
    assert got and all(abs(r - 0.3) <= 1e-6 for r in got)


@pytest.mark.parametrize("end", [-1.0, 1.0])
def test_roots_at_the_ends_are_kept_within_a_hair_and_dropped_beyond(end):
    """A root 1e-10 outside [-1, 1] is reported at the end itself; one 1e-6 outside is not reported."""
    got = _roots_in((NODES - end * (1 + 1e-10)) * (NODES - 5.0), NODES, -1.0, 1.0, DEG)
    assert got == [pytest.approx(end, abs=1e-15)] and min(max(got[0], -1.0), 1.0) == got[0]
    assert _roots_in((NODES - end * (1 + 1e-6)) * (NODES - 5.0), NODES, -1.0, 1.0, DEG) == []


def test_a_vanishing_or_non_finite_polynomial_has_no_roots():
    """All-zero values, and values with an inf or a nan, give no breakpoint (nothing to interpolate)."""
    assert _roots_in(np.zeros(9), NODES, 0.0, 1.0, DEG) == []
    bad = np.ones(9)
    bad[3] = math.inf
    assert _roots_in(bad, NODES, 0.0, 1.0, DEG) == []
    bad[3] = math.nan
    assert _roots_in(bad, NODES, 0.0, 1.0, DEG) == []


def test_a_constant_or_round_off_leading_term_gives_no_spurious_root():
    """A nonzero constant has no root; a line plus a quartic term at 1e-15 of it has exactly the line's root (the
    round-off-level trailing coefficient is dropped instead of producing huge spurious roots)."""
    assert _roots_in(np.full(9, 2.5), NODES, 0.0, 1.0, DEG) == []
    vals = (NODES - 0.4) + 1e-15 * NODES**4
    assert _roots_in(vals, NODES, -1.0, 1.0, DEG) == [pytest.approx(0.4, abs=1e-12)]


@pytest.mark.parametrize("m", [1, 2, 3])
def test_the_adjugate_times_the_matrix_is_the_determinant(m):
    """adj(M) M = M adj(M) = det(M) I for random 1x1..3x3 matrices, singular ones included; for 3x3 the rows of
    adj(M) are the cross products of M's columns (c2 x c3, c3 x c1, c1 x c2)."""
    rng = np.random.default_rng(m)
    for trial in range(50):
        M = rng.normal(size=(m, m))
        if trial % 5 == 0 and m > 1:
            M[:, -1] = M[:, 0] * 2.0  # singular
        A = _adjugate(M)
        d = float(np.linalg.det(M))
        assert A @ M == pytest.approx(d * np.eye(m), abs=1e-12)
        assert M @ A == pytest.approx(d * np.eye(m), abs=1e-12)
        if m == 3:
            c = M.T
            assert A == pytest.approx(np.array([np.cross(c[1], c[2]), np.cross(c[2], c[0]), np.cross(c[0], c[1])]))
        if m == 2:
            assert A == pytest.approx(np.array([[M[1, 1], -M[0, 1]], [-M[1, 0], M[0, 0]]]))


def test_the_breakpoints_of_three_contacts_bracket_every_outcome_change_too():
    """The construction holds for any number of contacts (margins use it for one and two): on four random
    three-contact states and commands, every change of the forward model's solution set along mu, scanned at 150
    points, brackets a returned breakpoint."""
    rng = np.random.default_rng(9)
    changes = 0
    for _ in range(4):
        state, v_c = random_state(rng, 3), rng.normal(size=3)
        bps = np.array(mu_breakpoints(state, v_c, 1.6))
        grid = np.linspace(0.0, 1.6, 150)
        prev = _outcome(state, v_c, grid[0])
        for a, b in itertools.pairwise(grid):
            cur = _outcome(state, v_c, b)
            if cur != prev:
                changes += 1
                assert np.any((bps >= a - 1e-9) & (bps <= b + 1e-9)), (a, b, prev, cur)
            prev = cur
    assert changes >= 2  # the scan saw changes to bracket


@pytest.mark.parametrize("v_c", [(0.0, -1.0, 0.0), (0.2, -1.0, 0.1), (0.0, -1.0, 0.3)])
def test_the_onset_of_wedging_is_a_breakpoint(v_c):
    """A block between two walls, pushed down: as mu grows past about 0.27 a jammed solution (both contacts
    sticking, v_o = 0) appears beside the motion; a returned breakpoint lies where the scan sees it appear (the jam
    cone's facet, the only condition that changes there)."""
    state, v = wedge_state(0.3), np.array(v_c)
    bps = np.array(mu_breakpoints(state, v, 1.0))
    grid = np.linspace(0.2, 0.35, 301)
    outs = [_outcome(state, v, m) for m in grid]
    onset = [k for k in range(1, len(grid)) if ("stick", "stick") in outs[k][1] and ("stick", "stick") not in
             outs[k - 1][1]]
    assert len(onset) == 1
    a, b = grid[onset[0] - 1], grid[onset[0]]
    assert np.any((bps >= a) & (bps <= b)), (a, b, bps)
