"""The index tables of the ``4**K`` mode assignments (which force columns and sign tests each uses), the friction-cone
rows of the contact forces, and the velocity families of singular assignments, shared by the reference model
(:mod:`synth.forward.reference`)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from synth._types import Array
from synth.forward.results import SEP, SLIDE_NEG, SLIDE_POS, STICK, Solution


@cache
def _tables(K: int) -> tuple[Any, ...]:
    """Index tables of the ``4**K`` mode assignments (depend on ``K`` only).

    Slots: variable / constraint slot ``2k`` is contact ``k``'s normal (``n'_k`` row, ``lam_n``),
    slot ``2k + 1`` its tangential one (``v_f_k`` row, ``lam_t``, sticking only). Columns of the
    universal force matrix: ``4k + (0: n', 1: v_f, 2: n' - mu v_f, 3: n' + mu v_f)``.
    """
    codes = np.array(list(itertools.product(range(4), repeat=K)), dtype=np.int64).reshape(4**K, K)
    nm, D = codes.shape[0], 2 * K
    used = np.zeros((nm, D), dtype=bool)
    used[:, 0::2] = codes != SEP
    used[:, 1::2] = codes == STICK
    colidx = np.zeros((nm, D), dtype=np.int64)
    base = 4 * np.arange(K)
    colidx[:, 0::2] = base + np.array([0, 0, 2, 3])[codes]
    colidx[:, 1::2] = base + 1
    size = used.sum(axis=1)
    sgn = np.array([0.0, 0.0, -1.0, 1.0])[codes]  # lam_t = sgn * mu * lam_n when sliding
    pair = used[:, :, None] & used[:, None, :]
    # Which of the 7 test rows of each contact apply (order: gap >= 0, -gap >= 0, slip >= 0,
    # -slip >= 0, lam_n >= 0, mu lam_n - lam_t >= 0, mu lam_n + lam_t >= 0), for a regular
    # assignment, a statically indeterminate one (no force tests: forces come later) and a
    # velocity family (equalities only).
    sep, stick = codes == SEP, codes == STICK
    pos, neg = stick | (codes == SLIDE_POS), stick | (codes == SLIDE_NEG)
    ones = np.ones_like(sep)
    t_reg = np.stack([ones, ~sep, pos, neg, ~sep, stick, stick], axis=2).reshape(-1, 7 * K)
    t_sing = np.stack([ones, ~sep, pos, neg, ~ones, ~ones, ~ones], axis=2).reshape(-1, 7 * K)
    t_fam = np.stack([~sep, ~sep, stick, stick, ~ones, ~ones, ~ones], axis=2).reshape(-1, 7 * K)
    for a in (codes, used, colidx, size, sgn, pair, t_reg, t_sing, t_fam):
        a.setflags(write=False)
    return codes, used, colidx, size, sgn, pair, t_reg, t_sing, t_fam


def _cone_rows(K: int, mu: Array) -> Array:
    """The friction-cone rows of every contact on ``lam = (lam_n, lam_t)`` (2K,): rows ``3k, 3k + 1, 3k + 2`` are
    ``lam_n_k``, ``mu_k lam_n_k - lam_t_k`` and ``mu_k lam_n_k + lam_t_k`` (each ``>= 0`` in the cone)."""
    C = np.zeros((3 * K, 2 * K))
    kk = np.arange(K)
    C[3 * kk, kk] = 1.0
    C[3 * kk + 1, kk] = C[3 * kk + 2, kk] = mu
    C[3 * kk + 1, K + kk] = -1.0
    C[3 * kk + 2, K + kk] = 1.0
    return C


def _output_rows(K: int, N: Array, F: Array, nhat: Array, fhat: Array, mu: Array, Bh: Array) -> tuple[Array, int, int]:
    """The rows ``A`` that turn an assignment's ``X = [v_o map; lam map]`` (``3 + 2K`` rows) into every output and test
    row (``A @ X``): ``v_o`` and ``lam``, the scaled reaction ``Bh v_o`` (minus ``Bh`` later), the normal and sliding
    speeds (as given and on unit rows), then the 7 test rows of each contact (gap >= 0, -gap >= 0, slip >= 0,
    -slip >= 0, lam_n >= 0, mu lam_n -+ lam_t >= 0). Returns ``(A, nl, o)``: ``nl = 3 + 2K`` and ``o`` the first
    test row."""
    nl = 3 + 2 * K
    A = np.zeros((3 + 2 * K + 3 + 4 * K + 7 * K, nl))
    A[:nl, :nl] = np.eye(nl)  # v_o, lam
    A[nl:nl + 3, :3] = Bh  # reaction B (v_o - v_c) (minus B below), scaled
    o = nl + 3
    A[o:o + K, :3], A[o + K:o + 2 * K, :3] = N.T, F.T  # normal and sliding speeds
    A[o + 2 * K:o + 3 * K, :3], A[o + 3 * K:o + 4 * K, :3] = nhat.T, fhat.T  # the same, unit rows
    o += 4 * K
    for k in range(K):  # the 7 test rows of contact k
        r = o + 7 * k
        A[r, :3], A[r + 1, :3] = nhat[:, k], -nhat[:, k]
        A[r + 2, :3], A[r + 3, :3] = fhat[:, k], -fhat[:, k]
        A[r + 4, 3 + k] = 1.0
        A[r + 5, 3 + k], A[r + 5, 3 + K + k] = mu[k], -1.0
        A[r + 6, 3 + k], A[r + 6, 3 + K + k] = mu[k], 1.0
    return A, nl, o


@dataclass
class _Family:
    """A velocity family of one mode assignment, in scaled units."""

    mode: int
    v: Array
    lam: Array
    lo: Array
    hi: Array
    c0: Array
    Cn: Array
    slack: Array
    v0: Array
    Vd: Array


def _same_family(a: Solution, b: Solution) -> bool:
    def close(x: Array | None, y: Array | None) -> bool:
        if x is None or y is None:
            return x is y
        with np.errstate(invalid="ignore"):
            return bool(np.all((x == y) | (np.abs(x - y) <= 1e-7 * (1.0 + np.abs(x)))))

    return close(a.v_o_range, b.v_o_range) and close(a.lam_n_range, b.lam_n_range) and close(a.lam_t_range,
                                                                                             b.lam_t_range)
