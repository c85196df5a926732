"""Tests of synth.forward.polytope (ranges over small polyhedra) against independent computations.

The reference is a separate brute-force computation: the polyhedron is cut by the box
``|y_i| <= M``, every vertex of the (now bounded) polytope is found by solving every square
subsystem, and a range end is infinite exactly when the boxed optimum grows with ``M``. No
lineality space, recession cone or tolerance logic of the library is shared. ``scipy``'s
``linprog`` is a second reference wherever it reports a definite status.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from synth.forward.polytope import _polytope, polyhedron_ranges

from ..strategies import SETTINGS
from .states import boxed_ranges

Array = NDArray[np.float64]







def linprog_ranges(c0: Array, Cn: Array, obj0: Array, objd: Array) -> tuple[Array, Array] | None | str:
    """The same ranges by HiGHS, or ``"unknown"`` when HiGHS gives no definite status."""
    from scipy.optimize import linprog

    d = Cn.shape[1]
    lo, hi = obj0.copy(), obj0.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        feas = linprog(np.zeros(d), A_ub=-Cn, b_ub=c0, bounds=[(None, None)] * d, method="highs")
        if feas.status == 2:
            return None
        if feas.status != 0:
            return "unknown"
        for j in range(obj0.shape[0]):
            for sense in (1.0, -1.0):
                r = linprog(sense * objd[j], A_ub=-Cn, b_ub=c0, bounds=[(None, None)] * d, method="highs")
                if r.status not in (0, 3):
                    return "unknown"
                val = -sense * math.inf if r.status == 3 else obj0[j] + sense * r.fun
                if sense > 0:
                    lo[j] = val
                else:
                    hi[j] = val
    return lo, hi


def same_ends(a: Array, b: Array, rtol: float = 1e-9) -> bool:
    """Equal infinite ends, finite ends equal to ``rtol`` (relative to ``max(1, |x|)``)."""
    fin = np.isfinite(a)
    return bool(np.array_equal(a[~fin], b[~fin]) and np.all(np.isfinite(b[fin]))
                and np.all(np.abs(a[fin] - b[fin]) <= rtol * np.maximum(1.0, np.abs(a[fin]))))


@st.composite
def integer_polyhedra(draw: st.DrawFn) -> tuple[Array, Array, Array, Array]:
    """``(c0, Cn, obj0, objd)`` with small integer entries: bounded, unbounded, lower-dimensional,
    with lines (rank-deficient ``Cn``) and empty, with many degenerate vertices."""
    d = draw(st.integers(1, 4))
    m = draw(st.integers(0, 7))
    ints = st.integers(-3, 3)
    Cn = np.array(draw(st.lists(st.lists(ints, min_size=d, max_size=d), min_size=m, max_size=m)), dtype=float)
    Cn = Cn.reshape(m, d)
    c0 = np.array(draw(st.lists(ints, min_size=m, max_size=m)), dtype=float)
    if m and draw(st.booleans()):  # a redundant copy of a row, or its opposite: equalities, degeneracy
        i = draw(st.integers(0, m - 1))
        sg = draw(st.sampled_from([1.0, -1.0]))
        Cn, c0 = np.vstack([Cn, sg * Cn[i]]), np.append(c0, sg * c0[i] + draw(st.integers(0, 1)))
    objd = np.array(draw(st.lists(st.lists(ints, min_size=d, max_size=d), min_size=3, max_size=3)), dtype=float)
    obj0 = np.array(draw(st.lists(ints, min_size=3, max_size=3)), dtype=float)
    return c0, Cn, obj0, objd


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 300})
@given(integer_polyhedra(), st.integers(0, 2**32 - 1))
def test_ranges_equal_an_independent_boxed_vertex_enumeration(poly: tuple[Array, Array, Array, Array],
                                                              seed: int) -> None:
    """Ranges, infinite ends and emptiness equal the brute-force boxed enumeration, in any coordinates."""
    c0, Cn, obj0, objd = poly
    ref = boxed_ranges(c0, Cn, obj0, objd)
    # The same polyhedron and objectives, rows scaled by 1e-3..1e3 and variables mixed: y = T u.
    rng = np.random.default_rng(seed)
    d = Cn.shape[1]
    T = rng.normal(size=(d, d)) + 2.0 * np.eye(d)
    w = 10.0 ** rng.uniform(-3, 3, size=Cn.shape[0])
    res = polyhedron_ranges(w * c0, (w[:, None] * Cn) @ T, obj0, objd @ T)
    if ref is None:
        assert res is None
        return
    assert res is not None
    assert same_ends(res.lo, ref[0], 1e-8) and same_ends(res.hi, ref[1], 1e-8), (res.lo, res.hi, ref)
    y = T @ res.point
    assert np.all(c0 + Cn @ y >= -1e-9 * max(1.0, float(np.max(np.abs(y))))), "the point is not in the polyhedron"


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 150})
@given(integer_polyhedra())
def test_ranges_equal_highs_where_highs_gives_a_definite_answer(poly: tuple[Array, Array, Array, Array]) -> None:
    """Where scipy's HiGHS reports optimal / unbounded / infeasible, it agrees with the exact ranges."""
    c0, Cn, obj0, objd = poly
    ref = linprog_ranges(c0, Cn, obj0, objd)
    res = polyhedron_ranges(c0, Cn, obj0, objd)
    if isinstance(ref, str):
        return
    if ref is None:
        assert res is None
        return
    assert res is not None
    assert same_ends(res.lo, ref[0], 1e-7) and same_ends(res.hi, ref[1], 1e-7), (res.lo, res.hi, ref)


def test_sampled_points_of_a_random_polytope_stay_within_the_ranges() -> None:
    """Points sampled in random polytopes (with an equality) never leave the ranges; finite ends are attained."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        d = int(rng.integers(2, 6))
        Cn = rng.normal(size=(3 * d, d))
        Cn[-1] = -Cn[0]  # an equality through the origin: a lower-dimensional polytope
        c0 = rng.uniform(0.0, 1.0, size=3 * d)  # the origin is inside
        c0[0] = c0[-1] = 0.0
        objd = rng.normal(size=(4, d))
        res = polyhedron_ranges(c0, Cn, np.zeros(4), objd)
        assert res is not None
        # Hit-and-run from the reported point: random directions on the equality, cut by the constraints.
        y = res.point
        n0 = Cn[0] / np.linalg.norm(Cn[0])
        for _ in range(300):
            u = rng.normal(size=d)
            u -= (u @ n0) * n0
            a, b = Cn @ u, c0 + Cn @ y
            neg, pos = a < -1e-12, a > 1e-12
            tmax = float(np.min(-b[neg] / a[neg], initial=math.inf))
            tmin = float(np.max(-b[pos] / a[pos], initial=-math.inf))
            t = rng.uniform(tmin, tmax) if math.isfinite(tmin) and math.isfinite(tmax) else (
                tmin + 10.0 if math.isfinite(tmin) else tmax - 10.0 if math.isfinite(tmax) else 0.0)
            y = y + t * u
            f = objd @ y
            assert np.all(f >= res.lo - 1e-9) and np.all(f <= res.hi + 1e-9)
        for j in range(4):
            vals = res.vertices @ objd[j]
            if math.isfinite(res.lo[j]):
                assert math.isclose(vals.min(), res.lo[j], abs_tol=1e-12)
            if math.isfinite(res.hi[j]):
                assert math.isclose(vals.max(), res.hi[j], abs_tol=1e-12)


def test_known_cones_lines_and_empty_sets() -> None:
    """A quadrant, a strip containing lines, a point and contradictory half-spaces give the textbook ranges."""
    I2 = np.eye(2)
    # Quadrant y >= 0: y_0 in [0, inf), y_0 - y_1 unbounded both ways, the origin its only vertex.
    r = polyhedron_ranges(np.zeros(2), I2, np.zeros(2), np.array([[1.0, 0.0], [1.0, -1.0]]))
    assert r is not None
    assert r.lo.tolist() == [0.0, -math.inf] and r.hi.tolist() == [math.inf, math.inf]
    assert np.allclose(r.vertices, [[0.0, 0.0]]) and r.rays.shape[0] == 2
    # Strip 0 <= y_0 + y_1 <= 1: a line in direction (1, -1); y_0 unbounded, y_0 + y_1 in [0, 1].
    Cs = np.array([[1.0, 1.0], [-1.0, -1.0]])
    r = polyhedron_ranges(np.array([0.0, 1.0]), Cs, np.zeros(2), np.array([[1.0, 0.0], [1.0, 1.0]]))
    assert r is not None and r.lineality.shape == (2, 1)
    assert r.lo.tolist() == [-math.inf, 0.0] and r.hi.tolist() == [math.inf, 1.0]
    # The point y = (1, 2) as four half-planes.
    Cp = np.vstack([I2, -I2])
    r = polyhedron_ranges(np.array([-1.0, -2.0, 1.0, 2.0]), Cp, np.zeros(1), np.array([[3.0, 1.0]]))
    assert r is not None and np.allclose(r.point, [1.0, 2.0]) and np.allclose([r.lo[0], r.hi[0]], [5.0, 5.0])
    # y_0 >= 1 and y_0 <= 0 (in 3-D): empty; a violated constant row: empty.
    Ce = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert polyhedron_ranges(np.array([-1.0, 0.0]), Ce, np.zeros(0), np.zeros((0, 3))) is None
    assert polyhedron_ranges(np.array([-1e-3]), np.zeros((1, 2)), np.zeros(0), np.zeros((0, 2))) is None
    # No constraint at all: the whole space.
    r = polyhedron_ranges(np.zeros(0), np.zeros((0, 2)), np.array([1.0]), np.array([[0.0, 2.0]]))
    assert r is not None and r.lo.tolist() == [-math.inf] and r.hi.tolist() == [math.inf]


@pytest.mark.parametrize("d", [1, 2, 3])
def test_forward_polytope_uses_the_exact_set_unless_it_is_empty(d: int) -> None:
    """forward._polytope ranges the exact set when it is non-empty, the slack-relaxed one otherwise."""
    e = np.eye(d)
    Cn = np.vstack([e[:1], -e[:1], e[1:], -e[1:]])  # 0 <= y_0 <= ..., |y_i| <= 1 for i > 0
    c0 = np.concatenate([[0.0, 0.5], np.ones(2 * (d - 1))])
    slack = np.full(Cn.shape[0], 0.25)
    res = _polytope(c0, Cn, np.zeros(1), e[:1], slack)
    assert res is not None and np.allclose([res[0][0], res[1][0]], [0.0, 0.5])  # exact: y_0 in [0, 0.5]
    c0[1] = -0.2  # y_0 <= -0.2 and y_0 >= 0: empty; relaxed by 0.25: -0.25 <= y_0 <= 0.05
    res = _polytope(c0, Cn, np.zeros(1), e[:1], slack)
    assert res is not None and np.allclose([res[0][0], res[1][0]], [-0.25, 0.05])
    c0[1] = -0.6  # empty even relaxed
    assert _polytope(c0, Cn, np.zeros(1), e[:1], slack) is None


# The polytope on which HiGHS (scipy 1.17.1) returned "model_status is Unknown" (issue 11): the force
# family of four sticking contacts in tests/test_forward.py::test_every_solution_..._coulomb_...[4].
FAILED_C0 = [-0.10768143473244177, -0.20855208069467723, -0.030872928765988475, -0.06691275836814434,
             -0.08853131337549874, -0.052987787765083644, -0.14110511234879797, -0.15217448913447112,
             0.09446559868775029, 0.09665142873291856, -0.06010617270503282, 0.19089608387734075]
FAILED_CN = [
    [-0.22024750437943638, -0.25203286244194417, 0.049647049324025916, 0.10032839697430854, 0.03467796380402771],
    [-0.36400279028799276, 0.005025579253189971, 0.41185628352877895, -0.0398547363868873, -0.27847382460513936],
    [-0.12570800294912116, -0.5654097404086995, -0.301468218179963, 0.26293058464645985, 0.35557877619206824],
    [0.042540700986118375, 0.15265525653186646, 0.14376072292994732, 0.41198387596011077, 0.5851804687234393],
    [-0.5573536155150118, 0.46036463739941, 0.3664337650571309, 0.32064922779261357, 0.6792819923666313],
    [0.6473263189615328, -0.13750192458289925, -0.062382806995712775, 0.5506881558721003, 0.5583626057402644],
    [0.004994039067358628, 0.1241264391914873, -0.24547330566789816, 0.13214147057339545, -0.15303136955932792],
    [0.3494724809281202, 0.26531088307534, 0.4107709825508173, 0.4237123888765006, 0.015530342163508438],
    [-0.34743002868363715, -0.21454589687741707, -0.5111641707817739, -0.3696694309577358, -0.07811680975357613],
    [-0.062471129300614915, -0.01883690844046271, 0.016599779644878875, 0.19892643143770408, -0.13437402591695777],
    [0.2988097672171348, -0.4814103359428354, 0.3500421418570063, 0.05798528512280625, -0.4283467004374653],
    [-0.38334647359774476, 0.45591999799349153, -0.32757911431880965, 0.2112044272140604, 0.2465101032557569]]
FAILED_OBJ0 = [-0.10768143473244177, -0.06691275836814434, -0.14110511234879797, 0.09665142873291856,
               0.08883957596434437, 0.017771762805207546, 0.1233200439111107, 0.1255011282911868]
FAILED_OBJD = [
    [-0.22024750437943638, -0.25203286244194417, 0.049647049324025916, 0.10032839697430854, 0.03467796380402771],
    [0.042540700986118375, 0.15265525653186646, 0.14376072292994732, 0.41198387596011077, 0.5851804687234393],
    [0.004994039067358628, 0.1241264391914873, -0.24547330566789816, 0.13214147057339545, -0.15303136955932792],
    [-0.062471129300614915, -0.01883690844046271, 0.016599779644878875, 0.19892643143770408, -0.13437402591695777],
    [0.11914739366943582, -0.28521765983094477, -0.356662250854371, 0.15139266051667358, 0.3170263003986038],
    [0.6023399672382723, -0.2989332809911546, -0.21440828602642184, 0.11501946403974335, -0.06045969331318343],
    [-0.3484512548058787, -0.23992838997637855, -0.46096757666629556, -0.3966909099171182, -0.046823575958542286],
    [-0.3410781204074398, 0.46866516696816346, -0.33881062808790796, 0.07660957104562709, 0.3374284018466111]]


def test_the_polytope_highs_failed_on_has_the_brute_force_ranges() -> None:
    """The force family HiGHS could not range (issue 11) gets the ranges of the boxed enumeration."""
    c0, Cn = np.array(FAILED_C0), np.array(FAILED_CN)
    obj0, objd = np.array(FAILED_OBJ0), np.array(FAILED_OBJD)
    res = _polytope(c0, Cn, obj0, objd, np.full(12, 1e-9))
    assert res is not None
    ref = boxed_ranges(c0, Cn, obj0, objd)
    assert ref is not None
    assert same_ends(res[0], ref[0], 1e-9) and same_ends(res[1], ref[1], 1e-9), (res, ref)
    # lam_n of contacts 0, 3 bounded below by a squeeze; every upper end unbounded (a jammed state).
    assert np.all(np.isinf(res[1])) and res[0][0] > 0.1 and res[0][3] > 0.3
    assert np.all(c0 + Cn @ res[2] >= -1e-12)
