"""A command and what synth can promise about it, in one step: the command, its forward outcome, its margins.

``assess(problem, method)`` is what ``synth command``, ``synth margins`` and the comparison report share:
it computes the command of one method (``"closed-form"``, ``"qp"``, ``"max-margin"`` or
``"paper-literal"``), keeps a synth error instead of raising it, and judges the command with
:func:`synth.certify.margins.margins_from_state`. :attr:`Assessment.guaranteed` is the promise behind an exit
status 0: the predicted outcome is unique and in the desired modes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from synth.certify.margins import Margins, guaranteed, margins_from_state
from synth.commands.result import Command
from synth.errors import SynthError
from synth.geometry.state import contact_state
from synth.model.problem import Problem

#: The methods :func:`assess` knows, in the order reports show them.
METHODS = ("closed-form", "qp", "max-margin", "paper-literal")


def make_command(problem: Problem, method: str, *, solver: str | None = None, nominal: bool = False,
                 maximize_margin: bool | None = None) -> Command:
    """The command of ``method`` for ``problem`` at its start.

    ``"closed-form"``: Props. 5-8 (errata corrected); ``"paper-literal"``: as printed; ``"qp"``: the tracking
    QP (robust over ``[uncertainty]`` unless ``nominal``); ``"max-margin"``: the margin-first command.
    """
    from synth.commands.closed_form import closed_form_command
    from synth.commands.synthesize import synthesize
    from synth.errors import InputError

    if method == "closed-form":
        return closed_form_command(problem)
    if method == "paper-literal":
        return closed_form_command(problem, paper_literal=True)
    if method == "qp":
        return synthesize(problem, solver=solver, nominal=nominal, maximize_margin=maximize_margin)
    if method == "max-margin":
        return synthesize(problem, solver=solver, nominal=nominal, objective="max-margin")
    raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")


@dataclass(frozen=True)
class Assessment:
    """One method's command for a problem, or the error that prevented it, and its margins.

    Attributes
    ----------
    method : str
        One of :data:`METHODS`.
    command : Command or None
        The command (None when ``error``).
    error : SynthError or None
        Why there is no command (ill-posed, infeasible, solver failure).
    margins : Margins or None
        The command's margins (None without a command, or when ``margins_error``).
    margins_error : SynthError or None
        Why the margins could not be computed.
    """

    method: str
    command: Command | None
    error: SynthError | None
    margins: Margins | None
    margins_error: SynthError | None

    @property
    def guaranteed(self) -> bool:
        """The command's predicted outcome is unique and in the desired modes (exit status 0)."""
        if self.margins is not None:
            return self.margins.holds
        cmd = self.command
        return cmd is not None and cmd.predicted is not None and guaranteed(cmd.predicted, cmd.desired_modes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the command's document (:meth:`Command.to_dict`) with ``margins``, ``guaranteed``, and
        ``error`` / ``margins_error`` messages when there are."""
        if self.command is None:
            return {"method": self.method, "error": str(self.error), "guaranteed": False}
        d = self.command.to_dict()
        d["margins"] = None if self.margins is None else self.margins.to_dict()
        if self.margins_error is not None:
            d["margins_error"] = str(self.margins_error)
        d["guaranteed"] = self.guaranteed
        return d


def assess(problem: Problem, method: str, *, solver: str | None = None, nominal: bool = False,
           maximize_margin: bool | None = None, with_margins: bool = True) -> Assessment:
    """The command of ``method`` for ``problem`` (see :func:`make_command`) and its margins, with synth errors kept.

    The margins' certified scale is over the problem's ``[uncertainty]`` (the default set without one).
    """
    try:
        cmd = make_command(problem, method, solver=solver, nominal=nominal, maximize_margin=maximize_margin)
    except SynthError as exc:
        return Assessment(method, None, exc, None, None)
    if not with_margins:
        return Assessment(method, cmd, None, None, None)
    try:
        m = margins_from_state(contact_state(problem), cmd.v_c, cmd.desired_modes, size=problem.size,
                               uncertainty=problem.uncertainty)
    except SynthError as exc:
        return Assessment(method, cmd, None, None, exc)
    return Assessment(method, cmd, None, m, None)
