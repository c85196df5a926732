"""Type B: a vertex of the mobile object against an edge of a fixed object (eq. 2).

``n`` is the fixed edge's outward normal (constant in {W}), the contact point ``c`` is the mobile vertex in {W},
and ``D = n . a - n . R(phi) v`` for the fixed edge's first vertex ``a`` and the mobile vertex ``v`` in {T}.
"""

from __future__ import annotations

import math
from typing import Any

from synth._types import Array
from synth.model.kinds.base import ContactFloats, ContactKind, rot
from synth.model.polygon import Placement, Polygon


class VertexEdge(ContactKind):
    """Type B: mobile vertex ``mobile_index`` against edge ``fixed_index`` of a fixed polygon."""

    name = "B"
    mobile_feature = "vertex"
    fixed_feature = "edge"

    def contact_edge(self, mobile_index: int, fixed: int, fixed_index: int) -> str:
        return f"fixed[{fixed}] edge {fixed_index}"

    def line(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int,
             phi: float) -> tuple[Array, float]:
        a, _ = fixed.edge(fixed_index)
        n = fixed.edge_normal(fixed_index)
        v = mobile.vertices[mobile_index]
        return n, float(n @ a - n @ (rot(phi) @ v))

    def floats(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, x: float, y: float,
               phi: float) -> ContactFloats:
        co, si = math.cos(phi), math.sin(phi)
        vx, vy = mobile.points[mobile_index]
        cx, cy = x + co * vx - si * vy, y + si * vx + co * vy
        ax, ay = fixed.points[fixed_index]
        bx, by = fixed.points[(fixed_index + 1) % fixed.n]
        nx, ny = fixed.normals[fixed_index]
        D = nx * ax + ny * ay - (nx * (cx - x) + ny * (cy - y))
        return nx, ny, D, cx, cy, ax, ay, bx, by

    def gap_expression(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, x: Any, y: Any,
                       c: Any, s: Any) -> Any:
        a = fixed.vertices[fixed_index]
        b = fixed.vertices[(fixed_index + 1) % fixed.n]
        dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
        length = math.hypot(dx, dy)
        nx, ny = dy / length, -dx / length  # outward normal of the fixed edge (constant in {W})
        v = mobile.vertices[mobile_index]
        wx, wy = x + c * float(v[0]) - s * float(v[1]), y + s * float(v[0]) + c * float(v[1])
        return nx * (wx - float(a[0])) + ny * (wy - float(a[1]))

    def ruling_point(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, phi: float,
                     s: float) -> Array:
        a, b = fixed.edge(fixed_index)
        result: Array = a + s * (b - a) - rot(phi) @ mobile.vertices[mobile_index]
        return result

    def adjacency_centers(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int) -> list[float]:
        # both mobile edges leaving the vertex, rotated into {W}, must point to the free side: n . R(phi) d >= 0
        verts = mobile.vertices
        v = verts[mobile_index]
        n = fixed.edge_normal(fixed_index)
        psi = math.atan2(n[1], n[0])
        out = []
        for w in (verts[mobile_index - 1], verts[(mobile_index + 1) % len(verts)]):
            d = w - v
            out.append(psi - math.atan2(d[1], d[0]))
        return out

    def detection_sets(self, placement: Placement, mobile: Polygon, fixed: Polygon,
                       f: int) -> tuple[list[list[float]], Polygon]:
        return placement.world, fixed  # the mobile vertices in {W} against the fixed edges

    def indices(self, vertex: int, edge: int) -> tuple[int, int]:
        return vertex, edge


VERTEX_EDGE = VertexEdge()
