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

from synth._types import Array
from synth.checks import check_instance, check_number, show
from synth.errors import InputError
from synth.model.kinds import KINDS
from synth.model.polygon import Placement, Polygon, place
from synth.model.problem import ContactSpec, Pose, check_pose


def _candidates(pts: Array, poly: Polygon, tol: float) -> list[tuple[int, int]]:
    """Pairs (point, edge) with the point on the edge's segment within ``tol`` (``poly``'s
    :attr:`Polygon.segment_map`, in the frame of ``pts``): ``|gap| <= tol`` and ``-tol/L <= s <= 1 + tol/L``."""
    M, c, inv_len = poly.segment_map
    E = inv_len.shape[0]
    inside = np.abs(pts @ M - c) <= poly.segment_bounds(tol)
    ok = inside[:, :E] & inside[:, E:]
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(ok), strict=True)]


def _adjacent_ok(n: tuple[float, float], pts: list[list[float]], v: int, tol: float) -> bool:
    """Whether neither edge at vertex ``v`` of the polygon ``pts`` goes behind the other polygon's edge with
    outward unit normal ``n`` (into that polygon), within ``tol``."""
    ax, ay = pts[v]
    for wx, wy in (pts[v - 1], pts[(v + 1) % len(pts)]):
        dx, dy = wx - ax, wy - ay
        if n[0] * dx + n[1] * dy < -tol * max(1.0, math.hypot(dx, dy)):
            return False
    return True


def detect_contacts(mobile: Polygon, fixed: tuple[Polygon, ...], pose: Pose, tol: float, mu: float,
                    rho: float = 1.0, *, placement: Placement | None = None) -> list[ContactSpec]:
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
    placement : Placement, optional
        :func:`synth.model.polygon.place` of the polygons at ``pose``, if already computed.
    """
    del rho
    try:
        ok = (type(pose) is Pose and type(fixed) is tuple and 0.0 <= tol < math.inf and 0.0 <= mu < math.inf
              and math.isfinite(pose.x + pose.y + pose.phi))
    except TypeError:
        ok = False
    if not ok:
        _check_arguments(mobile, fixed, pose, tol, mu)
    pl = place(mobile, fixed, pose.x, pose.y, pose.phi) if placement is None else placement
    found: list[ContactSpec] = []
    for kind in KINDS.values():  # type B first, then A; each sorted by fixed polygon and feature
        of_kind: list[ContactSpec] = []
        for f, poly in enumerate(fixed):
            pts, edges = kind.detection_sets(pl, mobile, poly, f)
            listed: list[list[float]] | None = None
            for v, e in _candidates(pts, edges, tol):
                listed = pts.tolist() if listed is None else listed
                # the edges at the vertex must not enter the polygon of the edge (both in one frame)
                if _adjacent_ok(edges.normals[e], listed, v, tol):
                    mi, fi = kind.indices(v, e)
                    of_kind.append(ContactSpec(kind.name, mi, f, fi, mu))
        of_kind.sort(key=lambda c: (c.fixed, c.fixed_index, c.mobile_index))
        found += of_kind
    return found


def _check_arguments(mobile: Polygon, fixed: tuple[Polygon, ...], pose: Pose, tol: float, mu: float) -> None:
    """The checks of :func:`detect_contacts` (only run when its quick test of the arguments fails)."""
    check_instance(mobile, Polygon, "mobile")
    if not isinstance(fixed, tuple) or not all(isinstance(f, Polygon) for f in fixed):
        raise InputError(f"fixed must be a tuple of Polygon, got {type(fixed).__name__} {show(fixed)}")
    check_pose(pose)
    check_number(tol, "tol", 0.0)
    check_number(mu, "mu", 0.0)
