"""The command result and the desired motion shared by the closed form and the QP.

The desired motion ``v_t`` is Prop. 5 (one contact, with the eq. 12 erratum: ``p_aux`` by
rotation about the contact point) or Prop. 7 (two contacts: the C-edge tangent toward the goal).
Each contact's desired mode follows from the sliding speed ``v_f . v_t`` of its material point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from synth._types import Array
from synth.forward.results import Prediction

#: Relative size of ``n'^T B^-1 d`` (against ``|n'| |B^-1 d|``) at or below which a sliding contact's
#: reaction along its cone edge ``d`` does not press it (the closed form and the QP refuse such a mode).
PRESS_TOL = 1e-12


class SolverInfo(NamedTuple):
    """How a QP was solved: backend, status, KKT residuals and wall time [s]."""

    name: str
    status: str
    primal_residual: float
    dual_residual: float
    duality_gap: float
    solve_time: float
    iterations: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return self._asdict()


@dataclass(frozen=True, slots=True)
class Command:
    """A commanded velocity and what it is meant to and predicted to do.

    Attributes
    ----------
    method : str
        ``"closed-form"``, ``"closed-form (paper-literal)"`` or ``"qp"``.
    v_c : array (3,)
        Commanded velocity in ``(x, y, q)`` [length/s].
    v_t : array (3,)
        Desired motion (Prop. 5 or 7) [length/s].
    v_f : array (3,)
        ``v_c - v_t``: the contact-maintaining component [length/s].
    desired_modes : tuple of str
        Per contact: ``"slide+"``, ``"slide-"`` or ``"stick"``.
    predicted : Prediction or None
        Forward-model outcome of ``v_c`` at the nominal contact state.
    solver : SolverInfo or None
        For QP commands.
    details : dict
        Method-specific data (chosen cone edges, targets, scenarios).
    """

    method: str
    v_c: Array
    v_t: Array
    v_f: Array
    desired_modes: tuple[str, ...]
    predicted: Prediction | None = None
    solver: SolverInfo | None = None
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the document of ``synth command --json`` without margins)."""
        return {
            "method": self.method,
            "v_c": [float(x) for x in self.v_c],
            "v_t": [float(x) for x in self.v_t],
            "v_f": [float(x) for x in self.v_f],
            "desired_modes": list(self.desired_modes),
            "predicted": None if self.predicted is None else self.predicted.to_dict(),
            "solver": None if self.solver is None else self.solver.to_dict(),
            "tie": bool(self.details.get("tie", False)),
            "ties": list(self.details.get("ties", [])),
        }












