"""What every kind of basic contact defines: its features, and its C-face in numpy, plain-float and CasADi form."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from synth._types import Array
from synth.model.polygon import Placement, Polygon

#: ``(n_x, n_y, D, c_x, c_y, a_x, a_y, b_x, b_y)``: the normal and distance of the ruling line ``n . (x, y) = D``,
#: the contact point ``c`` and the end points ``a, b`` of the edge in contact, in {W}.
ContactFloats = tuple[float, float, float, float, float, float, float, float, float]


def rot(phi: float) -> Array:
    """``R(phi)``, shape (2, 2)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


class ContactKind(ABC):
    """A kind of basic contact (Def. 1): which feature of the mobile object meets which feature of a fixed one.

    A contact of this kind is given by ``mobile_index`` (the mobile feature), ``fixed`` (the fixed polygon) and
    ``fixed_index`` (its feature). Conventions (``conventions.md``): ``n`` points from the fixed object into the
    mobile one; the gap is ``n . (x, y) - D`` (eqs. 1-3), zero on the C-face and positive when separated.
    """

    #: The one-letter name used in problem files and outputs.
    name: str
    #: ``"vertex"`` or ``"edge"``: the mobile feature, then the fixed one.
    mobile_feature: str
    fixed_feature: str

    @property
    def file_keys(self) -> tuple[str, str]:
        """The problem file's keys of the two feature indices, e.g. ``("mobile_vertex", "fixed_edge")``."""
        return f"mobile_{self.mobile_feature}", f"fixed_{self.fixed_feature}"

    def describe(self, mobile_index: int, fixed: int, fixed_index: int) -> str:
        """A readable name, e.g. ``B: mobile vertex 0 / fixed[0] edge 2``."""
        return (f"{self.name}: mobile {self.mobile_feature} {mobile_index} / fixed[{fixed}] {self.fixed_feature} "
                f"{fixed_index}")

    def label(self, mobile_index: int, fixed: int, fixed_index: int) -> str:
        """A short label for tables and legends, e.g. ``B v0|f0.e2``: type, the mobile feature (``v`` vertex, ``e``
        edge) and its index, ``|``, the fixed polygon and its feature."""
        return f"{self.name} {self.mobile_feature[0]}{mobile_index}|f{fixed}.{self.fixed_feature[0]}{fixed_index}"

    @abstractmethod
    def contact_edge(self, mobile_index: int, fixed: int, fixed_index: int) -> str:
        """The edge in contact, named for a message (``fixed[0] edge 2`` or ``mobile edge 1``)."""

    @abstractmethod
    def line(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, phi: float) -> tuple[Array,
                                                                                                              float]:
        """The ruling line of the C-face at orientation ``phi``: ``(n (2,), D)`` with ``n . (x, y) = D`` (eq. 3)."""

    @abstractmethod
    def floats(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, x: float, y: float,
               phi: float) -> ContactFloats:
        """:meth:`line`, the contact point and the contact edge's end points at pose ``(x, y, phi)``, as plain
        floats (the control-rate path)."""

    @abstractmethod
    def gap_expression(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, x: Any, y: Any,
                       c: Any, s: Any) -> Any:
        """The exact gap as an expression of ``x, y`` and ``c = cos(phi), s = sin(phi)`` (CasADi symbols or
        floats): the signed distance of the contact vertex from the contact edge's line, positive when separated."""

    @abstractmethod
    def ruling_point(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int, phi: float,
                     s: float) -> Array:
        """The point ``(x, y)`` of the ruling segment at orientation ``phi`` where the contact point is at parameter
        ``s`` of the contact edge (Prop. 1)."""

    @abstractmethod
    def adjacency_centers(self, mobile: Polygon, fixed: Polygon, mobile_index: int, fixed_index: int) -> list[float]:
        """The centres ``c_k`` of the conditions ``cos(phi - c_k) >= 0`` under which the edges adjacent to the contact
        vertex do not enter the other object (the C-face's domain, Def. 3) [rad]."""

    @abstractmethod
    def detection_sets(self, placement: Placement, mobile: Polygon, fixed: Polygon,
                       f: int) -> tuple[list[list[float]], Polygon]:
        """For contact detection against fixed polygon ``fixed`` (number ``f``): the candidate vertices (``m``
        pairs ``[x, y]``) and the polygon whose edges they are tested against, in one frame (gaps and segment positions
        do not change under a rigid motion, so each kind uses the frame where the edges' data is cached)."""

    @abstractmethod
    def indices(self, vertex: int, edge: int) -> tuple[int, int]:
        """``(mobile_index, fixed_index)`` of a detected pair (vertex of :meth:`detection_sets`, edge of its
        polygon)."""
