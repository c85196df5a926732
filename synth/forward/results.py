"""The forward model's results: :class:`Solution` (one quasi-static motion and its forces) and :class:`Prediction`
(every motion for one command), and the mode labels; the types every forward path (reference, fast) returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from synth._types import Array

#: Contact-mode labels, indexed by the mode codes used internally.
MODES: tuple[str, ...] = ("separate", "stick", "slide+", "slide-")


SEP, STICK, SLIDE_POS, SLIDE_NEG = 0, 1, 2, 3


#: Largest number of simultaneous contacts :func:`predict` accepts (4**K mode assignments).
MAX_CONTACTS = 4


#: Solutions whose velocities differ by less than ``GROUP_FACTOR * tol`` (scaled) are one solution.
GROUP_FACTOR = 100.0


def _floats(a: Array | None) -> Any:
    """JSON-ready nested list; infinite range ends become ``None``."""
    if a is None:
        return None
    return [_floats(x) if np.ndim(x) else (float(x) if math.isfinite(float(x)) else None) for x in a]


@dataclass(frozen=True)
class Solution:
    """One quasi-static motion and its contact forces.

    Attributes
    ----------
    v_o : array (3,)
        Velocity of the object ``(v_x, v_y, v_q = rho omega)`` [length/s]. For a velocity family
        (``v_o_range`` not ``None``) a representative member.
    modes : tuple of str
        Per contact, in file order: ``"separate"``, ``"stick"``, ``"slide+"`` or ``"slide-"``,
        derived from the values (``lam_n ~ 0`` -> separate; ``v_f.v_o ~ 0`` -> stick; else the sign
        of ``v_f.v_o``).
    lam_n, lam_t : array (K,)
        Normal and tangential contact forces [force] (tangential along ``t = (n_y, -n_x)``).
        When ``indeterminate``, a representative of the solution family.
    reaction : array (3,)
        ``sum_k lam_n_k n'_k + lam_t_k v_f_k = B (v_o - v_c)``, the generalized contact force
        ``(F_x, F_y, tau / rho)`` [force].
    indeterminate : bool
        The forces (or the velocity) are not unique: ``lam_n``, ``lam_t`` (and ``v_o``) are a
        representative member of a convex family, whose ranges are given below.
    lam_n_range, lam_t_range : array (K, 2) or None
        ``[min, max]`` of each force over the family (``inf`` for an unbounded end, e.g. the
        internal squeeze force of a jammed peg); ``None`` when the forces are unique.
    v_o_range : array (3, 2) or None
        ``[min, max]`` of each velocity component over the family; ``None`` when ``v_o`` is unique
        (always, except in degenerate cases such as ``n'^T B^-1 e = 0``).
    normal_speed : array (K,)
        ``n'_k . v_o`` [length/s]: zero in contact, positive when separating.
    sliding_speed : array (K,)
        ``v_f_k . v_o`` [length/s]: sliding speed of the material point along ``t``.
    residual : float
        ``|B (v_c - v_o) + reaction|`` [force] (rounding level).
    """

    v_o: Array
    modes: tuple[str, ...]
    lam_n: Array
    lam_t: Array
    reaction: Array
    indeterminate: bool = False
    lam_n_range: Array | None = None
    lam_t_range: Array | None = None
    v_o_range: Array | None = None
    normal_speed: Array = field(default_factory=lambda: np.zeros(0))
    sliding_speed: Array = field(default_factory=lambda: np.zeros(0))
    residual: float = 0.0

    @property
    def velocity_unique(self) -> bool:
        """Whether ``v_o`` is a single velocity (not a velocity family)."""
        return self.v_o_range is None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``v_o``, ``modes``, ``lam_n``, ``lam_t``, ``reaction``, ``indeterminate``,
        and, for families, ``lam_n_range``, ``lam_t_range``, ``v_o_range`` (``None`` for an
        unbounded end).
        """
        d: dict[str, Any] = {
            "v_o": _floats(self.v_o),
            "modes": list(self.modes),
            "lam_n": _floats(self.lam_n),
            "lam_t": _floats(self.lam_t),
            "reaction": _floats(self.reaction),
            "indeterminate": bool(self.indeterminate),
        }
        if self.indeterminate:
            d["lam_n_range"] = _floats(self.lam_n_range)
            d["lam_t_range"] = _floats(self.lam_t_range)
            d["v_o_range"] = _floats(self.v_o_range)
        return d


@dataclass(frozen=True)
class Prediction:
    """Every motion the forward model admits for one command.

    Attributes
    ----------
    status : str
        ``"unique"`` (one solution with a unique velocity), ``"ambiguous"`` (several solutions,
        or a continuum of velocities) or ``"none"`` (no quasi-static solution).
    solutions : tuple of Solution
        Distinct solutions (distinct velocities); point solutions first, in mode-enumeration
        order, then velocity families.
    """

    status: str
    solutions: tuple[Solution, ...]

    def unique(self) -> Solution:
        """The single solution.

        Raises
        ------
        IllPosedError
            When the prediction is ``"ambiguous"`` or ``"none"``; the message lists the candidates.
        """
        from synth.errors import IllPosedError

        if self.status == "unique":
            return self.solutions[0]
        if self.status == "none":
            raise IllPosedError("the forward model has no quasi-static solution for this command")
        desc = "; ".join(f"v_o = {np.array2string(s.v_o, precision=4)} ({', '.join(s.modes)})"
                         + (" [velocity family]" if s.v_o_range is not None else "") for s in self.solutions)
        raise IllPosedError(f"the forward model's outcome is ambiguous: {len(self.solutions)} solutions: {desc}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``{"status", "solutions": [Solution.to_dict(), ...]}``."""
        return {"status": self.status, "solutions": [s.to_dict() for s in self.solutions]}
