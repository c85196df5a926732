"""Detection of the basic contacts active at a configuration.

A vertex-edge pair is a basic contact when the vertex lies on the edge's line within ``tol``
(``|gap| <= tol``), its projection lies inside the edge segment, and the edges adjacent to the
vertex do not enter the other object (the pair is inside the C-face's domain, Def. 3).
The gap and segment position of every vertex-edge pair are computed on plain floats (the vertices outside the
edges' polygon's grown bounding box skipped); only the candidates are checked further.
"""

from __future__ import annotations

import math
from typing import Any

from synth.checks import check_instance, check_number, show
from synth.errors import InputError
from synth.model.kinds import KINDS
from synth.model.polygon import Placement, Polygon, place
from synth.model.problem import ContactSpec, Pose, check_pose


def _segment_rows(poly: Polygon, tol: float) -> tuple[list[tuple[float, ...]], tuple[float, float, float, float]]:
    """Per edge ``(n_x, n_y, c_gap, ds_x, ds_y, c_s, 1/2 + tol/L)`` as floats (the columns of
    :attr:`Polygon.segment_map` and :meth:`Polygon.segment_bounds`) and the polygon's bounding box grown by ``2 tol``
    and a rounding margin (no point outside it is within ``tol`` of an edge segment); kept per polygon and ``tol``."""
    cache: dict[float, Any] = poly.__dict__.setdefault("_segment_rows", {})
    got: Any = cache.get(tol)
    if got is None:
        M, c, _ = poly.segment_map
        b = poly.segment_bounds(tol).tolist()
        E = M.shape[1] // 2
        Ml, cl = M.tolist(), c.tolist()
        rows = [(Ml[0][j], Ml[1][j], cl[j], Ml[0][E + j], Ml[1][E + j], cl[E + j], b[E + j]) for j in range(E)]
        v = poly.vertices
        x0, y0 = float(v[:, 0].min()), float(v[:, 1].min())
        x1, y1 = float(v[:, 0].max()), float(v[:, 1].max())
        m = 2.0 * tol + 1e-9 * (1.0 + max(x1 - x0, y1 - y0, abs(x0), abs(x1), abs(y0), abs(y1)))
        got = cache[tol] = (rows, (x0 - m, x1 + m, y0 - m, y1 + m))
    return got


def _candidates(pts: list[list[float]], poly: Polygon, tol: float) -> list[tuple[int, int]]:
    """Pairs (point, edge) with the point on the edge's segment within ``tol`` (``poly``'s
    :attr:`Polygon.segment_map`, in the frame of ``pts``): ``|gap| <= tol`` and ``|s - 1/2| <= 1/2 + tol/L``, in
    the order (point, then edge). Plain floats: for the few vertices of a control loop several times faster than
    the vectorized test (numpy's per-call overhead); points outside the grown bounding box are skipped."""
    rows, (x0, x1, y0, y1) = _segment_rows(poly, tol)
    out = []
    for i, (px, py) in enumerate(pts):
        if px < x0 or px > x1 or py < y0 or py > y1:
            continue
        for j, (nx, ny, cg, sx, sy, cs, bs) in enumerate(rows):
            g = px * nx + py * ny - cg
            if -tol <= g <= tol:
                u = px * sx + py * sy - cs
                if -bs <= u <= bs:
                    out.append((i, j))
    return out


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
        ok = (type(pose) is Pose and type(mobile) is Polygon and type(fixed) is tuple and 0.0 <= tol < math.inf
              and 0.0 <= mu < math.inf and math.isfinite(pose.x + pose.y + pose.phi))
    except TypeError:
        ok = False
    if not ok:
        _check_arguments(mobile, fixed, pose, tol, mu)
    pl = place(mobile, fixed, pose.x, pose.y, pose.phi) if placement is None else placement
    found: list[ContactSpec] = []
    for kind in KINDS.values():  # type B first, then A; each sorted by fixed polygon and feature
        of_kind: list[ContactSpec] = []
        for f, poly in enumerate(fixed):
            listed, edges = kind.detection_sets(pl, mobile, poly, f)
            for v, e in _candidates(listed, edges, tol):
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
