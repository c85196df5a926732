r"""Is the goal on the listed contacts? The goal's distance from their C-faces, and the goal moved onto them.

A compliant motion keeps its contacts, so it can only reach a goal on their C-face (one contact) or C-edge (two).
At the goal's orientation ``phi`` each C-face is the ruling line ``n . (x, y) = D(phi)`` (eq. 3) and the gap of the
goal is ``g = n . (x_goal, y_goal) - D`` [length] (positive: on the free side, the contact would have to break;
negative: inside the fixed object). The goal *moved onto the contacts* keeps ``phi`` and moves ``(x, y)`` the least:

- one contact: along ``n`` onto its line, ``(x, y) - g n`` (distance ``|g|``);
- two contacts: to the intersection of the two lines (eq. 4), the one point of the C-edge at that orientation; when
  the lines are parallel, onto the first if they coincide, and nowhere otherwise.

Each contact's edge parameter at the (moved) goal tells whether its contact point is still on its contact edge
(``0..1``). Plain floats from the contact kinds' C-faces (:meth:`synth.model.kinds.ContactKind.floats`), so this
sits in the model layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class GoalCheck:
    """Where the goal is relative to the listed contacts (module docstring).

    Attributes
    ----------
    gaps : tuple of float
        Per contact, the goal's gap from its C-face [length].
    edge_params : tuple of float
        Per contact, the position of its contact point along its contact edge at the goal (0..1 inside).
    projected : (x, y, phi) or None
        The goal moved onto the contacts (``phi`` kept); None when the contacts' C-faces do not meet at ``phi``.
    projected_edge_params : tuple of float
        The edge parameters at the moved goal (empty without one).
    distance : float
        How far the goal is from ``projected`` [length] (``nan`` without it).
    tol : float
        The tolerance on gaps [length] (``1e-6 size``).
    """

    gaps: tuple[float, ...]
    edge_params: tuple[float, ...]
    projected: tuple[float, float, float] | None
    projected_edge_params: tuple[float, ...]
    distance: float
    tol: float

    @property
    def on_contacts(self) -> bool:
        """Whether every gap is within the tolerance."""
        return all(abs(g) <= self.tol for g in self.gaps)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``synth check --json``)."""
        proj = None if self.projected is None else dict(zip(("x", "y", "phi_rad"), self.projected, strict=True))
        return {"on_contacts": self.on_contacts, "gaps": list(self.gaps), "edge_params": list(self.edge_params),
                "distance": self.distance, "projected": proj,
                "projected_edge_params": list(self.projected_edge_params)}


def _line_and_param(kind: Any, mobile: Any, fixed: Any, mi: int, fi: int, x: float, y: float,
                    phi: float) -> tuple[float, float, float, float]:
    """``(n_x, n_y, D, edge parameter)`` of one contact at pose ``(x, y, phi)``."""
    nx, ny, D, cx, cy, ax, ay, bx, by = kind.floats(mobile, fixed, mi, fi, x, y, phi)
    dx, dy = bx - ax, by - ay
    s = ((cx - ax) * dx + (cy - ay) * dy) / (dx * dx + dy * dy)
    return nx, ny, D, s


def check_goal(mobile: Any, fixed: Sequence[Any], contacts: Sequence[Any], goal: tuple[float, float, float],
               tol: float) -> GoalCheck:
    """The :class:`GoalCheck` of ``goal = (x, y, phi)`` for ``contacts`` (specs with ``kind``, ``mobile_index``,
    ``fixed``, ``fixed_index``) between the polygon ``mobile`` and ``fixed``."""
    x, y, phi = (float(v) for v in goal)

    def at(px: float, py: float) -> list[tuple[float, float, float, float]]:
        return [_line_and_param(c.kind, mobile, fixed[c.fixed], c.mobile_index, c.fixed_index, px, py, phi)
                for c in contacts]

    here = at(x, y)
    gaps = tuple(nx * x + ny * y - D for nx, ny, D, _ in here)
    params = tuple(s for *_, s in here)
    proj: tuple[float, float] | None
    if not here:
        proj = (x, y)
    elif len(here) == 1:
        (nx, ny, _, _), g = here[0], gaps[0]
        proj = (x - g * nx, y - g * ny)
    else:
        (n1x, n1y, D1, _), (n2x, n2y, D2, _) = here[:2]
        det = n1x * n2y - n1y * n2x
        if abs(det) > 1e-9:
            proj = ((D1 * n2y - n1y * D2) / det, (n1x * D2 - D1 * n2x) / det)
        else:
            same = n1x * n2x + n1y * n2y > 0
            apart = abs(D1 - D2) if same else abs(D1 + D2)
            proj = (x - gaps[0] * n1x, y - gaps[0] * n1y) if apart <= tol else None
    if proj is None:
        return GoalCheck(gaps, params, None, (), math.nan, tol)
    moved = at(*proj)
    return GoalCheck(gaps, params, (proj[0], proj[1], phi), tuple(s for *_, s in moved),
                     math.hypot(proj[0] - x, proj[1] - y), tol)
