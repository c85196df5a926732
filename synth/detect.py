"""Detection of the basic contacts active at a configuration.

A vertex-edge pair is a basic contact when the vertex lies on the edge's line within ``tol``
(``|gap| <= tol``), its projection lies inside the edge segment, and the edges adjacent to the
vertex do not enter the other object (the pair is inside the C-face's domain, Def. 3).
All vertex-edge gaps are computed at once (arrays ``(vertices, edges)``); only the candidates
are checked further.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .polygon import Polygon
from .problem import ContactSpec, Pose

Array = NDArray[np.float64]


def _edges(v: Array) -> tuple[Array, Array, Array, Array]:
    """Start points, directions, lengths and outward unit normals of a CCW polygon's edges."""
    d = np.roll(v, -1, axis=0) - v
    L = np.hypot(d[:, 0], d[:, 1])
    n = np.column_stack((d[:, 1], -d[:, 0])) / L[:, None]
    return v, d, L, n


def _candidates(pts: Array, frames: tuple[Array, Array, Array, Array], tol: float) -> list[tuple[int, int]]:
    """Pairs (point, edge) with the point on the edge's segment within ``tol`` (``frames`` from :func:`_edges`)."""
    a, d, L, n = frames
    rel = pts[:, None, :] - a[None, :, :]
    gap = np.einsum("pek,ek->pe", rel, n)
    s = np.einsum("pek,ek->pe", rel, d) / (L * L)[None, :]
    slack = (tol / L)[None, :]
    ok = (np.abs(gap) <= tol) & (s >= -slack) & (s <= 1.0 + slack)
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(ok), strict=True)]


def _adjacent_ok(n: Array, apex: Array, prev: Array, nxt: Array, side: float, tol: float) -> bool:
    for w in (prev, nxt):
        dd = w - apex
        if side * float(n @ dd) < -tol * max(1.0, math.hypot(dd[0], dd[1])):
            return False
    return True


def detect_contacts(mobile: Polygon, fixed: tuple[Polygon, ...], pose: Pose, tol: float, mu: float,
                    rho: float = 1.0) -> list[ContactSpec]:
    """Basic contacts active at ``pose``, type B first, each sorted by feature index.

    Parameters
    ----------
    mobile : Polygon
        Mobile polygon in {T}.
    fixed : tuple of Polygon
        Fixed polygons in {W}.
    pose : Pose
        Configuration of {T}.
    tol : float
        Gap and edge tolerance [length].
    mu : float
        Friction coefficient given to the detected contacts.
    rho : float
        Radius of gyration [length] (kept for a uniform signature; detection is purely geometric).
    """
    del rho
    wv = mobile.transformed(pose.x, pose.y, pose.phi)
    nm = mobile.n
    b_found: list[ContactSpec] = []
    a_found: list[ContactSpec] = []
    mob = _edges(wv)
    mob_n = mob[3]
    for f, poly in enumerate(fixed):
        fv = poly.vertices
        fix = poly.edge_frames
        fix_n = fix[3]
        for v, e in _candidates(wv, fix, tol):
            if _adjacent_ok(fix_n[e], wv[v], wv[v - 1], wv[(v + 1) % nm], +1.0, tol):
                b_found.append(ContactSpec("B", v, f, e, mu))
        for m, e in _candidates(fv, mob, tol):
            # n (from the fixed object into the mobile one) is minus the mobile edge's outward normal
            if _adjacent_ok(-mob_n[e], fv[m], fv[m - 1], fv[(m + 1) % poly.n], -1.0, tol):
                a_found.append(ContactSpec("A", e, f, m, mu))
    b_found.sort(key=lambda c: (c.fixed, c.fixed_index, c.mobile_index))
    a_found.sort(key=lambda c: (c.fixed, c.fixed_index, c.mobile_index))
    return b_found + a_found
