"""The penetration depth of two placed polygons on plain floats (the simulator's per-step test).

The same numbers as :func:`synth.model.overlap.deepest_inside` (the even-odd crossing test of a ray toward ``+x``,
then the distance to the nearest edge, with the same arithmetic), on Python floats, and only for the points inside
the polygon's bounding box (grown by a margin far above rounding): a point outside it crosses no edge, or an even
number of them. For the few-vertex polygons of a control loop this is several times faster than the vectorized
test, whose cost is numpy's per-call overhead.
"""

from __future__ import annotations

import math
from typing import Any

from synth.model.polygon import Polygon

#: The bounding box is grown by this fraction of its size (plus this many units of length) before points are
#: skipped: rounding of the crossing abscissa is some 1e-16 of it.
BOX_MARGIN = 1e-9


def _edges(poly: Polygon) -> tuple[list[tuple[float, ...]], tuple[float, float, float, float]]:
    """Per edge ``(a_x, a_y, b_y, dx/dy, d_x, d_y, 1/|d|^2)`` as floats (the arrays of
    :attr:`Polygon.depth_arrays`) and the grown bounding box; computed once per polygon."""
    cached: Any = poly.__dict__.get("_depth_floats")
    if cached is not None:
        return cached
    ax, ay, by, inv_slope, _, d, inv_l2 = poly.depth_arrays
    rows = list(zip(ax.tolist(), ay.tolist(), by.tolist(), inv_slope.tolist(), d[:, 0].tolist(), d[:, 1].tolist(),
                    inv_l2.tolist(), strict=True))
    v = poly.vertices
    x0, y0 = float(v[:, 0].min()), float(v[:, 1].min())
    x1, y1 = float(v[:, 0].max()), float(v[:, 1].max())
    m = BOX_MARGIN * (1.0 + max(x1 - x0, y1 - y0, abs(x0), abs(x1), abs(y0), abs(y1)))
    out = (rows, (x0 - m, x1 + m, y0 - m, y1 + m))
    poly.__dict__["_depth_floats"] = out
    return out


def deepest_inside_floats(poly: Polygon, pts: list[list[float]]) -> float:
    """Largest depth of the points ``pts`` (``[x, y]`` pairs, in the polygon's frame) strictly inside ``poly``,
    0 when none is [length]: :func:`synth.model.overlap.deepest_inside` of ``poly.depth_arrays``."""
    rows, (x0, x1, y0, y1) = _edges(poly)
    best = 0.0
    for px, py in pts:
        if px < x0 or px > x1 or py < y0 or py > y1:
            continue
        inside = False
        for ax, ay, by, isl, _, _, _ in rows:
            if (ay > py) != (by > py) and ax + (py - ay) * isl > px:
                inside = not inside
        if not inside:
            continue
        d2 = math.inf
        for ax, ay, _, _, dx, dy, il2 in rows:
            rx, ry = px - ax, py - ay
            t = (rx * dx + ry * dy) * il2
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            ex, ey = rx - t * dx, ry - t * dy
            e2 = ex * ex + ey * ey
            if e2 < d2:
                d2 = e2
        d = math.sqrt(d2)
        if d > best:
            best = d
    return best
