"""A redundant constraint does not change a polyhedron: synth.forward.polytope's answer with and without it agree.

Each polyhedron lies in the box ``|y_j| <= 10``; the added row ``1 + e a . y >= 0`` (``|a| = 1``, ``e`` 1e-12 .. 1e-3)
holds on the whole box, so the set, its emptiness and its ranges are unchanged. Normalized, the row's offset is
``1 / e`` (up to 1e12): each row's feasibility must be judged by its own scale, not by the largest offset.
"""

from __future__ import annotations

import numpy as np
import pytest

from synth._types import Array
from synth.forward.polytope import polyhedron_ranges

from .test_polytope import same_ends


def boxed_polyhedron(seed: int) -> tuple[Array, Array, Array]:
    """``(c0, Cn, objd)``: the box ``|y| <= 10`` in ``R^d`` (d 2-4) and 1-4 random half-spaces; about half of them
    are empty (a half-space and its shifted opposite)."""
    rng = np.random.default_rng(seed)
    d = int(rng.integers(2, 5))
    rows, c0 = [np.eye(d), -np.eye(d)], [np.full(2 * d, 10.0)]
    for _ in range(int(rng.integers(1, 5))):
        a = rng.normal(size=d)
        rows.append(a[None, :])
        c0.append(rng.uniform(-3.0, 3.0, size=1))
    if rng.random() < 0.5:  # a slab of negative width: empty
        a = rng.normal(size=d)
        t = rng.uniform(-2.0, 2.0)
        rows += [a[None, :], -a[None, :]]
        c0 += [np.array([-t - 0.5]), np.array([t - 0.5])]
    return np.concatenate(c0), np.vstack(rows), rng.normal(size=(3, d))


@pytest.mark.parametrize("seed", range(60))
def test_a_nearly_constant_redundant_row_changes_nothing(seed: int) -> None:
    """With the redundant row of size 1e-12 .. 1e-3 the polyhedron is empty exactly when it is without it, and its
    ranges are the same (to 1e-9 relative)."""
    c0, Cn, objd = boxed_polyhedron(seed)
    rng = np.random.default_rng(1000 + seed)
    base = polyhedron_ranges(c0, Cn, np.zeros(3), objd)
    for e in (1e-12, 1e-9, 1e-6, 1e-3):
        a = rng.normal(size=Cn.shape[1])
        a /= np.linalg.norm(a)
        res = polyhedron_ranges(np.append(c0, 1.0), np.vstack([Cn, e * a]), np.zeros(3), objd)
        assert (res is None) == (base is None), (seed, e)
        if base is not None and res is not None:
            assert same_ends(res.lo, base.lo) and same_ends(res.hi, base.hi), (seed, e)


def test_an_empty_slab_stays_empty_beside_a_nearly_constant_row() -> None:
    """``y_0 >= 1``, ``y_0 <= -1`` in the box ``0 <= y_1 <= 1``, with the row ``1 + 1e-11 y_0 >= 0`` (normalized
    offset 1e11): empty. (With the largest normalized offset as every row's scale the tolerance was 10, and the
    point (0, 0.5), violating two rows by 1, came back.)"""
    c0 = np.array([-1.0, -1.0, 0.0, 1.0, 1.0])
    Cn = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [1e-11, 0.0]])
    assert polyhedron_ranges(c0[:4], Cn[:4], np.zeros(2), np.eye(2)) is None
    assert polyhedron_ranges(c0, Cn, np.zeros(2), np.eye(2)) is None
