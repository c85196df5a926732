"""synth.forward.polytope on nearly degenerate polyhedra: a polyhedron with a known point is never reported empty.

The rows are perturbed copies of a few base rows (perturbations 1e-3 .. 1e-13), so the SVD accepts a full rank
whose singular values are each far above ``RANK_RTOL`` while their product is tiny. Every polyhedron is built
around a point ``y*`` (``c0 = -Cn y* + slack``, ``slack >= 0``, most rows active), so it is non-empty by
construction and every objective's range must contain its value at ``y*``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from synth._types import Array
from synth.forward.polytope import RANK_RTOL, SUBSET_RTOL, _singular, _volume_floor, polyhedron_ranges

from .test_polytope import linprog_ranges, same_ends


def near_parallel_rows(seed: int) -> tuple[Array, Array, Array, Array]:
    """``(Cn, y*, slack, objd)``: copies of 1-3 base rows in ``R^d`` (``d`` 2-5) perturbed by ``10^-U(3, 13)``,
    plus up to two generic rows; about 60 % of the rows active at ``y*``."""
    rng = np.random.default_rng(seed)
    d = int(rng.integers(2, 6))
    nb, copies = min(int(rng.integers(1, d + 2)), 3), int(rng.integers(2, 4))
    eps = 10.0 ** -rng.uniform(3, 13)
    base = rng.normal(size=(nb, d))
    Cn = np.concatenate([base[i] + eps * rng.normal(size=(copies, d)) for i in range(nb)]
                        + [rng.normal(size=(int(rng.integers(0, 3)), d))])
    ys = rng.normal(size=d) * 10 ** rng.uniform(-2, 2)
    slack = np.where(rng.random(Cn.shape[0]) < 0.6, 0.0, rng.random(Cn.shape[0]))
    return Cn, ys, slack, rng.normal(size=(3, d))


@pytest.mark.parametrize("block", range(8))
def test_a_polyhedron_around_a_known_point_is_not_empty_and_its_ranges_contain_the_point(block: int) -> None:
    """80 nearly degenerate polyhedra per block (240 of the first 4000 seeds were reported empty before the
    volume floor was made relative): each is non-empty, every range contains the objective at ``y*`` and the
    point returned satisfies every row to 1e-8 of the problem's scale."""
    for seed in range(80 * block, 80 * block + 80):
        Cn, ys, slack, objd = near_parallel_rows(seed)
        c0 = -Cn @ ys + slack
        res = polyhedron_ranges(c0, Cn, np.zeros(3), objd)
        assert res is not None, seed
        f = objd @ ys
        tol = 1e-6 * max(1.0, float(np.max(np.abs(f))))
        assert np.all(res.lo <= f + tol) and np.all(f <= res.hi + tol), seed
        scale = max(1.0, float(np.max(np.abs(c0))), float(np.max(np.abs(res.point))))
        viol = -(c0 + Cn @ res.point) / np.linalg.norm(Cn, axis=1)
        assert float(np.max(viol)) <= 1e-8 * scale, seed


def subset_volumes(A: Array, k: int) -> Array:
    """The volume ``sqrt(det(A_J A_J^T))`` of every ``k``-subset ``J`` of the rows of ``A``."""
    return np.array([math.sqrt(max(0.0, float(np.linalg.det(A[list(J)] @ A[list(J)].T))))
                     for J in itertools.combinations(range(A.shape[0]), k)])


@pytest.mark.parametrize("seed", range(40))
def test_the_largest_subset_volume_exceeds_the_volume_floor(seed: int) -> None:
    """Cauchy-Binet: for unit rows of rank ``r`` (the SVD's, after the projection onto the pointed part), some
    ``r``-subset and some ``(r - 1)``-subset span a volume above the floor (so the rank the SVD accepts always
    has subsets to build vertices and rays on), and the floor never exceeds ``SUBSET_RTOL``."""
    Cn, _, _, _ = near_parallel_rows(seed)
    A = Cn / np.linalg.norm(Cn, axis=1)[:, None]
    _, S, Wt = np.linalg.svd(A)
    r = int(np.sum(S > RANK_RTOL * S[0]))  # as polyhedron_ranges: the pointed part's rows, renormalized
    A = A @ Wt[:r].T
    A /= np.linalg.norm(A, axis=1)[:, None]
    for k in (r, r - 1) if r > 1 else (1,):
        fl = _volume_floor(_singular(A), A.shape[0], k)
        assert 0.0 < fl <= SUBSET_RTOL
        assert float(np.max(subset_volumes(A, k))) > fl, (seed, k)


def test_a_cone_of_three_nearly_parallel_rows_has_its_apex_and_three_rays() -> None:
    """``{y : y0 >= 0, y0 + 1e-8 y1 >= 0, y0 + 1e-8 y2 >= 0}`` (every 3-subset spans a volume 1e-16, far below
    SUBSET_RTOL): the apex 0 is its vertex, its rays are (0, 1, 0), (0, 0, 1) and (1e-8, -1, -1) / sqrt(2) (the
    lines where two rows vanish, on the third's side), and the ranges agree with HiGHS."""
    Cn = np.array([[1.0, 0.0, 0.0], [1.0, 1e-8, 0.0], [1.0, 0.0, 1e-8]])
    objd = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1e-8, 0.0], [0.0, 0.0, -1.0]])
    res = polyhedron_ranges(np.zeros(3), Cn, np.zeros(4), objd)
    assert res is not None
    assert np.allclose(res.vertices, 0.0, atol=1e-12) and res.lineality.shape == (3, 0)
    want = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1e-8, -1.0, -1.0] / np.linalg.norm([1e-8, -1.0, -1.0])])
    assert res.rays.shape == (3, 3)
    for u in want:
        assert float(np.min(np.max(np.abs(res.rays - u), axis=1))) < 1e-9
    ref = linprog_ranges(np.zeros(3), Cn, np.zeros(4), objd)
    assert isinstance(ref, tuple)
    assert same_ends(res.lo, ref[0]) and same_ends(res.hi, ref[1])
    assert res.hi[0] == 0.0 and res.lo[2] == 0.0


def test_the_relaxed_cone_is_not_empty_either() -> None:
    """The same three rows shifted outwards by 1e-9 (``c0 = 1e-9``): a full-dimensional polyhedron with the apex
    ``(-1e-9, 0, 0)``; it was reported empty when the subset floor was an absolute volume."""
    Cn = np.array([[1.0, 0.0, 0.0], [1.0, 1e-8, 0.0], [1.0, 0.0, 1e-8]])
    res = polyhedron_ranges(np.full(3, 1e-9), Cn, np.zeros(1), np.array([[1.0, 0.0, 0.0]]))
    assert res is not None
    assert np.allclose(res.vertices, [[-1e-9, 0.0, 0.0]], atol=1e-15)
    assert math.isclose(res.lo[0], -1e-9, rel_tol=1e-9) and res.hi[0] == math.inf
