"""Ranges, vertices, rays and lineality of synth.forward.polytope against polyhedra known by construction.

Every polyhedron here is built from a description whose Minkowski-Weyl decomposition is known exactly
(boxes, simplices, simplicial cones, slabs, half-spaces, whole spaces), then moved by a rotation and a
translation, its rows scaled by positive factors, permuted and duplicated. The ranges are recomputed
independently from the known decomposition and checked against scipy's HiGHS; the documented tolerances
(ZERO_RTOL, RANK_RTOL, SUBSET_RTOL, FEAS_RTOL, RAY_ATOL, OBJ_RTOL, OBJ_ATOL, the distinctness tolerances and
the one-parameter rules of ``_polytope`` / ``_interval``) are tried on both sides, several exactly at the
threshold (inputs chosen so that the compared quantity is computed without rounding).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from synth._types import Array
from synth.errors import InputError
from synth.forward.polytope import (
    FEAS_RTOL,
    OBJ_ATOL,
    OBJ_RTOL,
    RAY_ATOL,
    SUBSET_RTOL,
    ZERO_RTOL,
    _distinct,
    _interval,
    _polytope,
    _rays,
    _singular,
    _vertices,
    _volume_floor,
    polyhedron_ranges,
)

from .test_polytope import linprog_ranges, same_ends


def rotation(d: int, seed: int) -> Array:
    """A random orthogonal ``d x d`` matrix."""
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(d, d)))
    return q * np.sign(np.diag(r))


def same_rows(X: Array, Y: Array, tol: float = 1e-9) -> bool:
    """``X`` and ``Y`` hold the same rows (as sets, each row once), to ``tol`` in the max norm."""
    if X.shape != Y.shape:
        return False
    used = np.zeros(Y.shape[0], dtype=bool)
    for x in X:
        hit = np.nonzero(~used & (np.max(np.abs(Y - x), axis=1, initial=0.0) <= tol))[0]
        if hit.size == 0:
            return False
        used[hit[0]] = True
    return True


def ranges_from_decomposition(V: Array, R: Array, L: Array, objd: Array) -> tuple[Array, Array]:
    """``min`` / ``max`` of ``objd @ y`` over ``span(L) + conv(V) + cone(R)``, from the decomposition alone."""
    lo, hi = np.zeros(objd.shape[0]), np.zeros(objd.shape[0])
    for j, e in enumerate(objd):
        if L.shape[1] and np.max(np.abs(e @ L)) > 1e-12:
            lo[j], hi[j] = -math.inf, math.inf
            continue
        er = R @ e
        hi[j] = math.inf if np.any(er > 1e-12) else float(np.max(V @ e))
        lo[j] = -math.inf if np.any(er < -1e-12) else float(np.min(V @ e))
    return lo, hi


#: Polyhedra ``{z : c0 + C z >= 0}`` with their vertices (of the pointed part, i.e. projected on the
#: orthogonal complement of the lineality space), unit extreme rays and lineality basis, by construction.
_G = np.array([[1.0, 0.2, 0.1], [0.3, 1.0, -0.4], [0.5, 0.6, 1.0]])  # generators of a skewed simplicial cone
_PYR = np.array([[1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, -1.0, 1.0]])  # 4 facets at the apex
KNOWN: dict[str, tuple[list[float], list[list[float]], list[list[float]], list[list[float]], list[list[float]]]] = {
    # name: (c0, C, vertices, unit rays, lineality basis (as rows))
    "box": ([0, 0, 0, 1, 2, 3], [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, -1, 0], [0, 0, -1]],
            [[a, b, c] for a in (0, 1) for b in (0, 2) for c in (0, 3)], [], []),
    "simplex": ([0, 0, 0, 1], [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, -1, -1]],
                [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [], []),
    "skew_cone": ([0, 0, 0], np.linalg.inv(_G).tolist(), [[0, 0, 0]],
                  (_G.T / np.linalg.norm(_G, axis=0)[:, None]).tolist(), []),
    "pyramid": ([0, 0, 0, 0, 1], [*_PYR.tolist(), [0, 0, -1]],  # apex (0,0,0) with 4 active rows, base z = 1
                [[0, 0, 0], [1, 1, 1], [1, -1, 1], [-1, 1, 1], [-1, -1, 1]], [], []),
    "quadrant_dup": ([0, 0, 0], [[1, 0], [0, 1], [1, 0]], [[0, 0]], [[1, 0], [0, 1]], []),
    "segment_dup": ([0, 0, 1, 0], [[1], [1], [-1], [2]], [[0], [1]], [], []),
    "half_line_down": ([2], [[-1]], [[2]], [[-1]], []),
    "half_line_up": ([1], [[1]], [[-1]], [[1]], []),
    "half_plane": ([-1], [[1, 1]], [[0.5, 0.5]], [[0.5 ** 0.5, 0.5 ** 0.5]], [[0.5 ** 0.5, -(0.5 ** 0.5)]]),
    "slab": ([1, 1], [[1, 0, 0], [-1, 0, 0]], [[1, 0, 0], [-1, 0, 0]], [], [[0, 1, 0], [0, 0, 1]]),
    "whole_plane": ([], [], [[0, 0]], [], [[1, 0], [0, 1]]),
    "constant_rows": ([0, 2], [[0, 0], [0, 0]], [[0, 0]], [], [[1, 0], [0, 1]]),
}


def moved(name: str, seed: int) -> tuple[Array, Array, Array, Array, Array, Array]:
    """``KNOWN[name]`` rotated (y = Q z + t), its rows scaled by positive factors, permuted and one duplicated:
    ``(c0, Cn, vertices, rays, lineality, t)`` in ``y``."""
    c0z, Cz, Vz, Rz, Lz = KNOWN[name]
    d = len(Vz[0])
    C = np.array(Cz, dtype=float).reshape(len(c0z), d)
    c = np.array(c0z, dtype=float)
    rng = np.random.default_rng(seed)
    Q, t = rotation(d, seed), rng.normal(size=d)
    # z = Q^T (y - t): c + C Q^T (y - t) >= 0
    Cn, c0 = C @ Q.T, c - C @ Q.T @ t
    if c0.size:
        w = 10.0 ** rng.uniform(-2, 2, size=c0.size)
        perm = rng.permutation(c0.size)
        Cn, c0 = (w[:, None] * Cn)[perm], (w * c0)[perm]
        Cn, c0 = np.vstack([Cn, 3.0 * Cn[:1]]), np.append(c0, 3.0 * c0[0])
    V = np.array(Vz, dtype=float) @ Q.T
    L = (np.array(Lz, dtype=float).reshape(-1, d) @ Q.T).T
    if L.shape[1]:  # the vertices of the pointed part sit on the complement of the lineality space through t
        t = t - L @ (L.T @ t)
    R = np.array(Rz, dtype=float).reshape(-1, d) @ Q.T
    return c0, Cn, V + t, R, L, t


@pytest.mark.parametrize("name", sorted(KNOWN))
@pytest.mark.parametrize("seed", [0, 1])
def test_decomposition_of_polyhedra_known_by_construction(name: str, seed: int) -> None:
    """Rotated, translated, row-scaled, permuted and duplicated polyhedra give their known distinct vertices, unit
    extreme rays and lineality, the centroid of the vertices as point, and the ranges of the decomposition and
    of HiGHS."""
    c0, Cn, V, R, L, _ = moved(name, seed)
    d = Cn.shape[1]
    objd = np.vstack([np.eye(d), np.random.default_rng(seed + 7).normal(size=(3, d)), np.zeros((1, d))])
    obj0 = np.arange(objd.shape[0], dtype=float)
    res = polyhedron_ranges(c0, Cn, obj0, objd)
    assert res is not None
    assert same_rows(res.vertices, V), (res.vertices, V)
    assert same_rows(res.rays, R), (res.rays, R)
    assert np.allclose(np.linalg.norm(res.rays, axis=1), 1.0)
    assert res.lineality.shape == L.shape and np.allclose(res.lineality @ res.lineality.T, L @ L.T)
    assert np.allclose(res.point, V.mean(axis=0), atol=1e-9)
    assert np.all(c0 + Cn @ res.point >= -1e-9 * np.maximum(1.0, np.abs(c0)))
    lo, hi = ranges_from_decomposition(V, R, L, objd)
    assert same_ends(res.lo, obj0 + lo) and same_ends(res.hi, obj0 + hi), (res.lo, res.hi, obj0 + lo, obj0 + hi)
    ref = linprog_ranges(c0, Cn, obj0, objd) if Cn.shape[0] else (obj0 + lo, obj0 + hi)
    assert not isinstance(ref, str) and ref is not None
    assert same_ends(res.lo, ref[0], 1e-7) and same_ends(res.hi, ref[1], 1e-7)


@pytest.mark.parametrize("name", ["box", "skew_cone", "pyramid", "simplex"])
def test_ranges_are_invariant_under_an_affine_change_of_variables(name: str) -> None:
    """Substituting y = T z + t (T invertible, not orthogonal) leaves the ranges of f(y) unchanged; the vertices
    move by the same map."""
    c0, Cn, V, _, _, _ = moved(name, 3)
    d = Cn.shape[1]
    rng = np.random.default_rng(11)
    T, t = rng.normal(size=(d, d)) + 2.0 * np.eye(d), rng.normal(size=d)
    objd = rng.normal(size=(4, d))
    a = polyhedron_ranges(c0, Cn, np.zeros(4), objd)
    b = polyhedron_ranges(c0 + Cn @ t, Cn @ T, objd @ t, objd @ T)
    assert a is not None and b is not None
    assert same_ends(a.lo, b.lo, 1e-9) and same_ends(a.hi, b.hi, 1e-9)
    assert same_rows(b.vertices @ T.T + t, V, 1e-9)


def test_duplicating_every_row_leaves_the_decomposition_unchanged() -> None:
    """A copy of every row describes the same set: the lineality, vertices and rays stay the same, also for rows
    whose spread (4e-11) is below the rank tolerance, a ratio of singular values that duplication does not change."""
    for eps in (4e-11, 0.3):
        Cn = np.array([[1.0, eps], [1.0, -eps]])
        c0 = np.array([1.0, 1.0])
        objd = np.eye(2)
        a = polyhedron_ranges(c0, Cn, np.zeros(2), objd)
        for k in (2, 3):
            b = polyhedron_ranges(np.tile(c0, k), np.tile(Cn, (k, 1)), np.zeros(2), objd)
            assert a is not None and b is not None
            assert a.lineality.shape == b.lineality.shape
            assert same_rows(a.vertices, b.vertices) and same_rows(a.rays, b.rays)
            assert same_ends(a.lo, b.lo) and same_ends(a.hi, b.hi)
    # The spread below RANK_RTOL is a line (the 2-D lineality), above it a wedge with a vertex.
    thin = polyhedron_ranges(np.ones(2), np.array([[1.0, 4e-11], [1.0, -4e-11]]), np.zeros(0), np.zeros((0, 2)))
    wide = polyhedron_ranges(np.ones(2), np.array([[1.0, 4e-10], [1.0, -4e-10]]), np.zeros(0), np.zeros((0, 2)))
    assert thin is not None and thin.lineality.shape == (2, 1)
    assert wide is not None and wide.lineality.shape == (2, 0)


def test_inputs_are_read_as_real_numbers_of_any_type() -> None:
    """Integers, float32 and exact fractions with the same values give the same result as float64."""
    Q = rotation(3, 5).astype(np.float32).astype(float)  # exactly representable in float32
    Cn = np.vstack([Q, -Q])
    c0 = np.array([0.0, 0.0, 0.0, 1.0, 2.0, 3.0])
    obj0, objd = np.array([1.0, -2.0]), np.array([[1.0, 2.0, 0.0], [0.0, 0.0, 3.0]])
    ref = polyhedron_ranges(c0, Cn, obj0, objd)
    assert ref is not None
    variants = [
        (c0.astype(np.float32), Cn.astype(np.float32), obj0.astype(np.float32), objd.astype(np.float32)),
        (c0.astype(int), Cn, obj0.astype(int), objd.astype(int)),
        ([Fraction(x) for x in c0], [[Fraction(x) for x in r] for r in Cn],
         [Fraction(x) for x in obj0], [[Fraction(x) for x in r] for r in objd]),
    ]
    for a, b, c, d in variants:
        res = polyhedron_ranges(a, b, c, d)  # type: ignore[arg-type]
        assert res is not None
        assert res.lo.dtype == np.float64 and res.hi.dtype == np.float64
        assert np.allclose(res.lo, ref.lo, rtol=0, atol=1e-12) and np.allclose(res.hi, ref.hi, rtol=0, atol=1e-12)
        assert np.allclose(res.point, ref.point, rtol=0, atol=1e-12)
    # Integer constants of an unbounded objective: the infinite end is representable.
    r = polyhedron_ranges(np.array([0]), np.array([[1]]), np.array([2]), np.array([[1]]))
    assert r is not None and r.lo.tolist() == [2.0] and r.hi.tolist() == [math.inf]


def test_the_decomposition_is_read_only() -> None:
    """The returned vertices and rays cannot be modified in place."""
    res = polyhedron_ranges(np.zeros(2), np.eye(2), np.zeros(1), np.ones((1, 2)))
    assert res is not None
    for X in (res.vertices, res.rays):
        assert not X.flags.writeable
        with pytest.raises(ValueError):
            X[...] = 1.0


def test_without_objectives_the_point_and_decomposition_are_still_returned() -> None:
    """With no objective, a non-empty polyhedron still gives a point in it and unit rays (if any)."""
    for d in (1, 2, 3):
        Cn, c0 = np.eye(d), np.zeros(d)  # the orthant
        res = polyhedron_ranges(c0, Cn, np.zeros(0), np.zeros((0, d)))
        assert res is not None and res.lo.shape == (0,)
        assert np.all(c0 + Cn @ res.point >= 0.0)
        assert np.allclose(np.linalg.norm(res.rays, axis=1), 1.0)


def test_no_free_parameter_ranges_are_the_constants() -> None:
    """With d = 0 the objectives are constants: their range is obj0 when the constant rows hold."""
    res = polyhedron_ranges(np.array([1.0, 0.0]), np.zeros((2, 0)), np.array([3.0, -1.0]), np.zeros((2, 0)))
    assert res is not None and res.lo.tolist() == [3.0, -1.0] and res.hi.tolist() == [3.0, -1.0]
    assert res.point.shape == (0,)


def test_a_constant_objective_does_not_stop_the_others() -> None:
    """A zero objective before others: each later objective still gets its own range."""
    res = polyhedron_ranges(np.array([0.0, 1.0]), np.array([[1.0], [-1.0]]), np.array([5.0, 0.0, 1.0]),
                            np.array([[0.0], [2.0], [-1.0]]))
    assert res is not None
    assert res.lo.tolist() == [5.0, 0.0, 0.0] and res.hi.tolist() == [5.0, 2.0, 1.0]


# ---------------------------------------------------------------- tolerances, both sides


def test_constant_rows_are_those_below_zero_rtol_of_the_largest_row() -> None:
    """A row with |Cn_i| <= ZERO_RTOL max(1, max |Cn|) is a constant (its c0 = -1 makes P empty); a larger one is a
    constraint (y_0 >= 1 / |Cn_i|, so P is not empty); the threshold follows the largest row above 1."""
    for big in (1.0, 1e3):
        for f, empty in ((1.0, True), (0.5, True), (1.5, False), (2.0, False)):
            n = f * ZERO_RTOL * big
            Cn = np.array([[n, 0.0], [0.0, big]])
            res = polyhedron_ranges(np.array([-1.0, 0.0]), Cn, np.zeros(1), np.array([[1.0, 0.0]]))
            assert (res is None) == empty, (big, f)
            if res is not None:
                assert math.isclose(res.lo[0], 1.0 / n, rel_tol=1e-9) and res.hi[0] == math.inf


def test_a_constant_row_holds_within_feas_rtol() -> None:
    """A constant row c0_i >= -FEAS_RTOL max(1, |c0_i|) holds (0 and exactly -FEAS_RTOL included); below it P
    is empty."""
    for c, empty in ((0.0, False), (-FEAS_RTOL, False), (-0.5 * FEAS_RTOL, False), (-1.5 * FEAS_RTOL, True),
                     (-2.0 * FEAS_RTOL, True), (-1e3, True), (1e3, False)):
        res = polyhedron_ranges(np.array([c, 0.0]), np.array([[0.0], [1.0]]), np.zeros(1), np.ones((1, 1)))
        assert (res is None) == empty, c


@pytest.mark.parametrize("scale", [1.0, 1e3])
def test_vertices_are_feasible_within_the_relative_eps(scale: float) -> None:
    """The interval scale <= y <= scale - g: empty for g > eps = FEAS_RTOL max(1, |c0|, |y|), a (merged) vertex for
    g <= eps; exactly at g = eps as well (|c0| = 0 there, so every quantity is exact)."""
    eps = FEAS_RTOL * scale
    for f, empty in ((0.5, False), (1.0, False), (1.5, True), (3.0, True)):
        g = f * eps
        if scale == 1.0:  # y >= 0, -y - g >= 0: exact arithmetic
            c0 = np.array([0.0, -g])
        else:
            c0 = np.array([-scale, scale - g])
        res = polyhedron_ranges(c0, np.array([[1.0], [-1.0]]), np.zeros(1), np.ones((1, 1)))
        assert (res is None) == empty, (scale, f)
        if res is not None:
            assert res.vertices.shape[0] == 1 and res.rays.shape[0] == 0


@pytest.mark.parametrize("scale", [1.0, 1e3])
def test_vertices_closer_than_the_distinctness_tolerance_merge(scale: float) -> None:
    """The segment [s, s + L] has two vertices when L > FEAS_RTOL max(1, |y|) and one (merged) when L <= it,
    including L equal to it; the point is then that vertex, else the midpoint."""
    tol = FEAS_RTOL * scale
    for f, nv in ((0.5, 1), (1.0, 1), (1.5, 2), (4.0, 2)):
        L = f * tol
        s = 0.0 if scale == 1.0 else scale
        c0 = np.array([-s, s + L]) if scale != 1.0 else np.array([0.0, L])
        res = polyhedron_ranges(c0, np.array([[1.0], [-1.0]]), np.zeros(1), np.ones((1, 1)))
        assert res is not None and res.vertices.shape[0] == nv, (scale, f, res)
        if nv == 2:
            assert math.isclose(res.hi[0] - res.lo[0], L, rel_tol=1e-3) and math.isclose(res.lo[0], s, abs_tol=1e-15)
            assert math.isclose(res.point[0], s + 0.5 * L, rel_tol=1e-12, abs_tol=1e-20)


def test_distinct_drops_rows_within_tol_of_an_earlier_row() -> None:
    """_distinct: a row within tol (max norm; tol inclusive) of an earlier row is a repeat; one row stays."""
    X = np.array([[0.0, 0.0], [1e-10, 0.0], [3e-10, 0.0], [3e-10, 1e-10], [0.0, 0.0]])
    out = _distinct(X, np.full(5, 1e-10))
    assert out.tolist() == [[0.0, 0.0], [3e-10, 0.0]]
    assert _distinct(X[:1], np.full(1, 1e-10)).tolist() == [[0.0, 0.0]]
    assert _distinct(X[:2], np.full(2, 0.5e-10)).shape[0] == 2
    assert _distinct(np.zeros((2, 1)), np.full(2, 1e-10)).shape[0] == 1


def test_nearly_parallel_rows_with_contradictory_constants_are_empty() -> None:
    """_vertices: unit rows so nearly parallel that every r-subset spans a volume of about 1e-16 still build
    vertices (the floor is relative to the singular values), and with contradictory constants (w_0 >= 1 about,
    w_0 <= -1) every one of them fails a row: the polyhedron is empty, as HiGHS finds."""
    dl = 1e-8
    A = np.array([[1, 0, 0], [1, dl, 0], [1, 0, dl], [-1, 0, 0]], dtype=float)
    A /= np.linalg.norm(A, axis=1)[:, None]
    b = np.array([-1.0, -1.0, -1.0, -1.0])
    assert _volume_floor(_singular(A), 4, 3) < 1e-17
    W = _vertices(A, b)
    assert W.shape == (0, 3)
    assert polyhedron_ranges(b, A, np.zeros(1), np.array([[1.0, 0.0, 0.0]])) is None
    assert linprog_ranges(b, A, np.zeros(1), np.array([[1.0, 0.0, 0.0]])) is None


#: Two unit rows (1, 0, 0), (1, q, s) whose generalized cross product (0, -s, q), as computed from 2 x 2
#: determinants, has a norm exactly SUBSET_RTOL (found by search; q^2 + s^2 ~ 1e-22, so the second row is unit).
Q_EXACT, S_EXACT = 8.403173735402453e-12, 5.420947442342747e-12


def test_a_ray_needs_a_subset_volume_above_the_volume_floor() -> None:
    """_rays: the pair of rows spanning a volume 0.9 times the (r - 1)-subset floor gives no ray; at 1.1 times it
    its null direction is a (unit) ray of the cone; every ray returned is unit and in the cone. The floor here is
    below SUBSET_RTOL (the product of the two largest singular values is below sqrt(C(3, 2)))."""
    u0 = np.array([0.0, -S_EXACT, Q_EXACT]) / math.hypot(Q_EXACT, S_EXACT)
    floor = _volume_floor(_singular(np.array([[1.0, 0.0, 0.0], [1.0, Q_EXACT, S_EXACT], u0])), 3, 2)
    assert 0.5 * SUBSET_RTOL < floor < SUBSET_RTOL
    for f, found in ((0.9, False), (1.1, True)):
        q, s = f * floor / SUBSET_RTOL * Q_EXACT, f * floor / SUBSET_RTOL * S_EXACT
        u = np.array([0.0, -s, q]) / math.hypot(q, s)
        A = np.array([[1.0, 0.0, 0.0], [1.0, q, s], u])
        assert math.isclose(_volume_floor(_singular(A), 3, 2), floor, rel_tol=1e-9)
        R = _rays(A)
        assert np.allclose(np.linalg.norm(R, axis=1), 1.0) and np.all(R @ A.T >= -RAY_ATOL)
        assert bool(np.any(np.max(np.abs(R - u), axis=1) <= 1e-6)) == found, (f, R)


#: Rows (1, s1), (-1, -s2), (0, 1): the candidate rays next to (0, 1) meet one row each at exactly -RAY_ATOL (found
#: by search); the exact cone is {0}, within RAY_ATOL it contains the direction (0, 1).
S1_EXACT, S2_EXACT = 3.061302244168568e-12, 1.3061302244168563e-11


def test_a_recession_direction_may_violate_a_row_by_ray_atol() -> None:
    """_rays: a unit direction with A u >= -RAY_ATOL (equality included) is a ray; one violating a row by 2 RAY_ATOL
    is not."""
    A = np.array([[1.0, S1_EXACT], [-1.0, -S2_EXACT], [0.0, 1.0]])
    R = _rays(A)
    assert R.shape[0] == 1 and np.max(np.abs(R[0] - [0.0, 1.0])) < 1e-10
    assert float(np.min(A @ R[0])) == -RAY_ATOL
    A2 = np.array([[1.0, S1_EXACT], [-1.0, -(S2_EXACT + 1e-11)], [0.0, 1.0]])
    assert _rays(A2).shape[0] == 0


def test_rays_closer_than_1e3_ray_atol_merge() -> None:
    """_rays of the wedge between (0, 1) and (delta, ~1): two rays for delta above 1e3 RAY_ATOL, one below."""
    for f, n in ((1.0005, 2), (1.01, 2), (0.9995, 1), (0.5, 1)):
        dl = f * 1e3 * RAY_ATOL
        A = np.array([[1.0, 0.0], [-math.sqrt(1.0 - dl * dl), dl]])
        R = _rays(A)
        assert R.shape[0] == n, (f, R)
        assert np.all(R @ A.T >= -RAY_ATOL) and np.allclose(np.linalg.norm(R, axis=1), 1.0)


def test_objectives_below_obj_atol_are_constant() -> None:
    """On the slab |y_0| <= 1 (a line along y_1), an objective with max |objd_j| <= OBJ_ATOL (equality included) is
    the constant obj0_j; above it, its component along the line makes it unbounded both ways."""
    c0, Cn = np.array([1.0, 1.0]), np.array([[1.0, 0.0], [-1.0, 0.0]])
    for f, const in ((0.5, True), (1.0, True), (2.0, False), (10.0, False)):
        res = polyhedron_ranges(c0, Cn, np.array([4.0]), np.array([[0.0, f * OBJ_ATOL]]))
        assert res is not None
        assert (res.lo[0], res.hi[0]) == ((4.0, 4.0) if const else (-math.inf, math.inf)), f


def test_growth_along_the_lineality_is_relative_to_the_objective() -> None:
    """On the slab |y_0| <= 1 (line along y_1), e = (1, g): unbounded for g > OBJ_RTOL |e|, the range [-1, 1] for
    g <= OBJ_RTOL |e| (equality exact, |e| = 1 in floating point); scaling e by s scales the range by s."""
    c0, Cn = np.array([1.0, 1.0]), np.array([[1.0, 0.0], [-1.0, 0.0]])
    lin = polyhedron_ranges(c0, Cn, np.zeros(0), np.zeros((0, 2)))
    assert lin is not None and np.array_equal(np.abs(lin.lineality), [[0.0], [1.0]])
    for f, bounded in ((0.5, True), (1.0, True), (2.0, False)):
        for s in (1.0, 1e3, 1e-3):
            e = s * np.array([1.0, f * OBJ_RTOL])
            res = polyhedron_ranges(c0, Cn, np.zeros(1), e[None, :])
            assert res is not None
            if bounded:
                assert math.isclose(res.lo[0], -s, rel_tol=1e-12) and math.isclose(res.hi[0], s, rel_tol=1e-12), (f, s)
            else:
                assert (res.lo[0], res.hi[0]) == (-math.inf, math.inf), (f, s)


def test_growth_along_a_ray_is_relative_to_the_objective() -> None:
    """On the quadrant y >= 0 (rays (1, 0), (0, 1)), e = s (-1, g) has max 0 for g <= OBJ_RTOL (equality exact)
    and inf above; e = s (1, -g) has min 0, resp. -inf; for any scale s."""
    lin = polyhedron_ranges(np.zeros(2), np.eye(2), np.zeros(1), np.zeros((1, 2)))
    assert lin is not None and same_rows(lin.rays, np.eye(2), 0.0)
    for f, bounded in ((0.5, True), (1.0, True), (2.0, False)):
        for s in (1.0, 1e3, 1e-3):
            e = s * np.array([[-1.0, f * OBJ_RTOL], [1.0, -f * OBJ_RTOL]])
            res = polyhedron_ranges(np.zeros(2), np.eye(2), np.zeros(2), e)
            assert res is not None
            assert res.hi[0] == (0.0 if bounded else math.inf) and res.lo[0] == -math.inf, (f, s)
            assert res.lo[1] == (0.0 if bounded else -math.inf) and res.hi[1] == math.inf, (f, s)


# ---------------------------------------------------------------- _polytope and _interval (d <= 1)


def test_polytope_without_parameters_tests_the_constants_within_slack() -> None:
    """With d = 0: feasible exactly when c0 >= -slack (equality included), the ranges being obj0 and the point empty."""
    obj0, objd = np.array([2.0]), np.zeros((1, 0))
    for c0, sl, ok in (([0.0, 0.5], [0.0, 0.0], True), ([-0.1], [0.25], True), ([-0.25], [0.25], True),
                       ([-1e-11], [0.0], False), ([-0.3], [0.25], False)):
        res = _polytope(np.array(c0), np.zeros((len(c0), 0)), obj0, objd, np.array(sl))
        assert (res is not None) == ok, (c0, sl)
        if res is not None:
            assert res[0].tolist() == [2.0] and res[1].tolist() == [2.0] and res[2].shape == (0,)


def test_one_parameter_representative_is_midpoint_or_finite_end_and_reflects() -> None:
    """With d = 1 the point is the midpoint of a bounded interval, its finite end, or 0 on the whole line; replacing
    y by -y negates it."""
    cases = [
        ([1.0, 2.0], [[1.0], [-1.0]], 0.5),  # -1 <= y <= 2
        ([1.0], [[-1.0]], 1.0),  # y <= 1
        ([-3.0], [[1.0]], 3.0),  # y >= 3
        ([1.0], [[0.0]], 0.0),  # a constant row: the whole line
        ([], [], 0.0),  # no row
    ]
    for c0, Cn, y in cases:
        c, C = np.array(c0), np.array(Cn).reshape(len(c0), 1)
        for sg in (1.0, -1.0):
            res = _polytope(c, sg * C, np.zeros(1), np.array([[1.0]]), np.zeros(len(c0)))
            assert res is not None
            assert res[2].dtype == np.float64 and res[2].tolist() == [sg * y], (c0, Cn, sg, res)
            assert np.all(c + sg * C[:, 0] * res[2][0] >= 0.0)


def test_one_parameter_constant_rows_are_below_1e13_of_the_largest_coefficient() -> None:
    """_interval: a coefficient <= 1e-13 max(1, max |a|) (equality included) makes a constant row (here violated:
    empty); a larger one a bound (y >= 1 / a_i)."""
    for big in (1.0, 1e3):
        for f, empty in ((1.0, True), (0.1, True), (1.5, False), (3.0, False)):
            ai = f * 1e-13 * big
            iv = _interval([0.0, -1.0], [big, ai], [0.0, 0.0])
            assert (iv is None) == empty, (big, f, iv)
            if iv is not None:
                assert iv == (1.0 / ai, math.inf)


def test_one_parameter_interval_is_invariant_under_scaling_all_rows() -> None:
    """_interval: multiplying every row (c0_i, a_i, slack_i) by s >= 1 describes the same set: the same interval."""
    for a1 in (1e-14, 1e-12):
        for s in (1.0, 1e3, 1e6):
            iv = _interval([0.0, -s], [s, s * a1], [0.0, 0.0])
            if a1 < 1e-13:
                assert iv is None, (a1, s)
            else:
                assert iv is not None and math.isclose(iv[0], 1.0 / a1, rel_tol=1e-12), (a1, s)


def test_one_parameter_constant_rows_hold_within_their_slack() -> None:
    """_interval: a row 0 y + c_i >= -slack_i holds for c_i >= -slack_i (equality included), in the exact pass too."""
    for c, sl, ok in ((0.0, 0.0, True), (-0.25, 0.25, True), (0.1, 0.2, True), (-0.3, 0.25, False)):
        iv = _interval([0.0, c], [1.0, 0.0], [0.0, sl])
        assert (iv == (0.0, math.inf)) if ok else (iv is None), (c, sl, iv)


def test_one_parameter_objectives_below_1e13_of_the_largest_are_constant() -> None:
    """_polytope d = 1 on y >= 0: an objective coefficient <= 1e-13 max(1, max |e|) (equality included) is a
    constant, a larger one is unbounded above; scaling every objective by s >= 1 scales the ranges by s."""
    for f, const in ((0.1, True), (1.0, True), (1.5, False), (3.0, False)):
        for s in (1.0, 1e3):
            objd = s * np.array([[1.0], [f * 1e-13]])
            res = _polytope(np.zeros(1), np.ones((1, 1)), np.array([0.0, 7.0]), objd, np.zeros(1))
            assert res is not None
            assert res[0].tolist() == [0.0, 7.0]
            assert res[1].tolist() == [math.inf, 7.0 if const else math.inf], (f, s)


def test_without_objectives_no_rays_are_computed_as_documented() -> None:
    """With no objective (p = 0) the decomposition's rays are empty, shape (0, d), even for an unbounded set (the
    documented shortcut: rays only decide unbounded maxima); with one objective the same set has its two rays."""
    c0 = np.zeros(2)
    Cn = np.array([[1.0, 0.0], [0.0, 1.0]])  # the quadrant y >= 0: rays (1, 0) and (0, 1)
    res = polyhedron_ranges(c0, Cn, np.zeros(0), np.zeros((0, 2)))
    assert res is not None and res.rays.shape == (0, 2)
    res1 = polyhedron_ranges(c0, Cn, np.zeros(1), np.array([[1.0, 1.0]]))
    assert res1 is not None and res1.rays.shape == (2, 2)
    assert sorted(map(tuple, np.round(res1.rays, 12).tolist())) == [(0.0, 1.0), (1.0, 0.0)]


@pytest.mark.parametrize("bad", ["c0", "Cn"])
@pytest.mark.parametrize("value", [-np.inf, np.inf, np.nan])
def test_non_finite_constraints_are_refused(bad: str, value: float) -> None:
    """An infinite or NaN constant or coefficient is an InputError (0 y - inf >= 0 would otherwise pass the
    relative constant-row test), not a polyhedron."""
    c0 = np.array([0.0, 1.0])
    Cn = np.array([[0.0, 0.0], [1.0, 0.0]])
    if bad == "c0":
        c0[0] = value
    else:
        Cn[1, 1] = value
    with pytest.raises(InputError, match="must be finite"):
        polyhedron_ranges(c0, Cn, np.zeros(1), np.array([[1.0, 0.0]]))
