"""Type A: an edge of the mobile object against a vertex of a fixed object (eq. 1).

``n = -R(phi) n_T`` for the mobile edge's outward normal ``n_T`` in {T} (``psi_W = psi_T + phi + pi``), the
contact point ``c`` is the fixed vertex ``m``, and ``D = n . m + d_T`` with ``d_T = n_T . u0`` (``u0`` the edge's
first vertex in {T}).
"""

from __future__ import annotations

import math
from typing import Any

from synth._types import Array
from synth.model.kinds.base import ContactFloats, ContactKind, rot
from synth.model.polygon import Placement, Polygon


class EdgeVertex(ContactKind):
    """Type A: mobile edge ``mobile_index`` against vertex ``fixed_index`` of a fixed polygon."""

    name = "A"
    mobile_feature = "edge"
    fixed_feature = "vertex"

    def contact_edge(self, mobile_index: int, fixed: int, fixed_index: int) -> str:
        return f"mobile edge {mobile_index}"

    def line(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int,
             phi: float) -> tuple[Array, float]:
        u0, _ = mobile.edge(mobile_index)
        n_T = mobile.edge_normal(mobile_index)
        n = -(rot(phi) @ n_T)
        m = fixed.vertices[fixed_index]
        return n, float(n @ m + n_T @ u0)

    def floats(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, x: float, y: float,
               phi: float) -> ContactFloats:
        co, si = math.cos(phi), math.sin(phi)
        tx, ty = mobile.normals[mobile_index]
        nx, ny = -(co * tx - si * ty), -(si * tx + co * ty)
        cx, cy = fixed.points[fixed_index]
        u0x, u0y = mobile.points[mobile_index]
        u1x, u1y = mobile.points[(mobile_index + 1) % mobile.n]
        ax, ay = x + co * u0x - si * u0y, y + si * u0x + co * u0y
        bx, by = x + co * u1x - si * u1y, y + si * u1x + co * u1y
        D = nx * cx + ny * cy + tx * u0x + ty * u0y
        return nx, ny, D, cx, cy, ax, ay, bx, by

    def gap_expression(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, x: Any, y: Any,
                       c: Any, s: Any) -> Any:
        u0 = mobile.vertices[mobile_index]
        u1 = mobile.vertices[(mobile_index + 1) % mobile.n]
        ax, ay = x + c * float(u0[0]) - s * float(u0[1]), y + s * float(u0[0]) + c * float(u0[1])
        bx, by = x + c * float(u1[0]) - s * float(u1[1]), y + s * float(u1[0]) + c * float(u1[1])
        dx, dy = bx - ax, by - ay
        length = (dx * dx + dy * dy) ** 0.5
        nx, ny = dy / length, -dx / length  # outward normal of the moved mobile edge, in {W}
        m = fixed.vertices[fixed_index]
        return nx * (float(m[0]) - ax) + ny * (float(m[1]) - ay)

    def ruling_point(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, phi: float,
                     s: float) -> Array:
        u0, u1 = mobile.edge(mobile_index)
        m = fixed.vertices[fixed_index]
        result: Array = m - rot(phi) @ (u0 + s * (u1 - u0))
        return result

    def adjacency_centers(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int) -> list[float]:
        # both fixed edges leaving the fixed vertex must stay out of the mobile object: n(phi) . d <= 0
        verts = fixed.vertices
        m = verts[fixed_index]
        n_T = mobile.edge_normal(mobile_index)
        out = []
        for w in (verts[fixed_index - 1], verts[(fixed_index + 1) % len(verts)]):
            d = w - m
            out.append(math.atan2(d[1], d[0]) - math.atan2(n_T[1], n_T[0]))
        return out

    def detection_sets(self, placement: Placement, mobile: Polygon, fixed: Polygon,
                       f: int) -> tuple[list[list[float]], Polygon]:
        return placement.fixed[f], mobile  # the fixed vertices in {T} against the mobile edges

    def indices(self, vertex: int, edge: int) -> tuple[int, int]:
        return edge, vertex


EDGE_VERTEX = EdgeVertex()
