"""The command result and the desired motion shared by the closed form and the QP.

The desired motion ``v_t`` is Prop. 5 (one contact, with the eq. 12 erratum: ``p_aux`` by
rotation about the contact point) or Prop. 7 (two contacts: the C-edge tangent toward the goal).
Each contact's desired mode follows from the sliding speed ``v_f . v_t`` of its material point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from synth._types import Array
from synth.errors import InputError
from synth.forward.results import Prediction, Solution
from synth.model.problem import Pose
from synth.model.units import twist, twist_dict, wrench_dict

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
        """JSON-ready form (``docs/output-format.md``): the fields, ``solve_time`` as ``solve_time_s``."""
        d = self._asdict()
        d["solve_time_s"] = d.pop("solve_time")
        return d


#: The command methods, one vocabulary for the API, the command line and every output (``docs/output-format.md``).
METHODS = ("closed-form", "qp", "max-margin", "paper-literal")


@dataclass(frozen=True, slots=True)
class Command:
    """A commanded velocity and what it is meant to and predicted to do.

    Attributes
    ----------
    method : str
        One of :data:`METHODS`: ``"closed-form"``, ``"qp"``, ``"max-margin"`` or ``"paper-literal"``.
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
    rho : float or None
        The radius of gyration of ``q = rho phi`` [length], for :meth:`twist` (set by :func:`synth.synthesize` and
        :func:`synth.closed_form_command`; None for a command built from a bare contact state).
    pose : Pose or None
        Where the command was computed (the object frame of :meth:`twist`).
    """

    method: str
    v_c: Array
    v_t: Array
    v_f: Array
    desired_modes: tuple[str, ...]
    predicted: Prediction | None = None
    solver: SolverInfo | None = None
    details: dict[str, Any] = field(default_factory=dict)
    rho: float | None = None
    pose: Pose | None = None

    def at(self, rho: float, pose: Pose) -> Command:
        """A copy that knows where it was computed (``rho`` and ``pose``), for :meth:`twist`."""
        from dataclasses import replace

        return replace(self, rho=rho, pose=pose)

    def twist(self, frame: str = "world", *, rho: float | None = None, phi: float | None = None) -> Array:
        """The commanded velocity as the planar twist ``(v_x, v_y, omega)`` a robot takes, shape ``(3,)``:
        ``omega = v_q / rho`` [rad/s]; ``(v_x, v_y)`` [length/s] in the world frame {W} (``frame="world"``) or
        in the object frame {T} (``frame="object"``, rotated by ``-phi``). ``rho`` and ``phi`` default to the
        command's own (:attr:`rho`, :attr:`pose`); see :mod:`synth.model.units`."""
        r, p = self._frame(rho, phi)
        return twist(self.v_c, r, p, frame)

    def _frame(self, rho: float | None, phi: float | None) -> tuple[float, float]:
        r = self.rho if rho is None else rho
        p = (self.pose.phi if self.pose is not None else None) if phi is None else phi
        if r is None or p is None:
            raise InputError("this command does not know where it was computed (rho, phi): it was built from a "
                             "contact state; pass rho= and phi=, or use synth.synthesize / synth.closed_form_command")
        return r, p

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the ``command`` of ``synth command --json`` without margins, ``docs/output-format.md``):
        the vectors, the twists (when :attr:`rho` is known), the desired modes, the prediction (each solution with
        its twists and contact wrench), the solver, and the closed form's tie."""
        known = self.rho is not None and self.pose is not None
        d: dict[str, Any] = {
            "method": self.method,
            "v_c": [float(x) for x in self.v_c],
            "v_t": [float(x) for x in self.v_t],
            "v_f": [float(x) for x in self.v_f],
        }
        if known:
            assert self.rho is not None and self.pose is not None
            d["twist_world"] = twist_dict(self.v_c, self.rho, self.pose.phi, "world")
            d["twist_object"] = twist_dict(self.v_c, self.rho, self.pose.phi, "object")
        d["desired_modes"] = list(self.desired_modes)
        d["predicted"] = (None if self.predicted is None else
                          prediction_dict(self.predicted, self.rho, None if self.pose is None else self.pose.phi))
        d["solver"] = None if self.solver is None else self.solver.to_dict()
        d["tie"] = bool(self.details.get("tie", False))
        d["ties"] = list(self.details.get("ties", []))
        return d

    def __repr__(self) -> str:
        v = ", ".join(f"{float(x):.4g}" for x in self.v_c)
        pred = "" if self.predicted is None else f", predicted {self.predicted.status}"
        return f"Command({self.method!r}, v_c=({v}), desired {'/'.join(self.desired_modes) or '-'}{pred})"

    def summary(self) -> str:
        """A few lines for a person: the vectors, the twist, the desired modes and the predicted outcome."""
        def vec(a: Any) -> str:
            return "(" + ", ".join(f"{float(x):+.4g}" for x in a) + ")"

        lines = [f"{self.method} command: v_c = {vec(self.v_c)} [length/s, (v_x, v_y, v_q = rho omega)]",
                 f"  v_t = {vec(self.v_t)} (desired motion), v_f = {vec(self.v_f)} (push)"]
        if self.rho is not None and self.pose is not None:
            tw, to = self.twist("world"), self.twist("object")
            lines.append(f"  twist (v_x, v_y, omega [rad/s]): world {vec(tw)}, object {vec(to)}")
        lines.append(f"  desired modes: {', '.join(self.desired_modes) or '-'}")
        if self.predicted is not None:
            lines.append(f"  predicted: {self.predicted.status}, "
                         + "; ".join(", ".join(s.modes) for s in self.predicted.solutions))
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        import html

        return "<pre>" + html.escape(self.summary()) + "</pre>"


def solution_dict(sol: Solution, rho: float | None, phi: float | None) -> dict[str, Any]:
    """One forward solution as JSON: :meth:`Solution.to_dict` with, when ``rho`` and ``phi`` are known, the motion's
    twists (``twist_world``, ``twist_object``) and the contact wrench on the object (``wrench_world``: the reaction
    ``(F_x, F_y, tau / rho)`` as ``(f_x, f_y, tau)``, ``tau`` about the origin of {T})."""
    d = sol.to_dict()
    if rho is not None and phi is not None:
        d["twist_world"] = twist_dict(sol.v_o, rho, phi, "world")
        d["twist_object"] = twist_dict(sol.v_o, rho, phi, "object")
        d["wrench_world"] = wrench_dict(sol.reaction, rho, phi, "world")
    return d


def prediction_dict(pred: Prediction, rho: float | None, phi: float | None) -> dict[str, Any]:
    """A prediction as JSON: ``{"status", "solutions": [solution_dict, ...]}``."""
    return {"status": pred.status, "solutions": [solution_dict(s, rho, phi) for s in pred.solutions]}
