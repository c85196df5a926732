"""Error hierarchy of synth.

Every error synth raises on purpose derives from :class:`SynthError`. Errors caused by
bad input also derive from :class:`ValueError`, so ``except ValueError`` keeps working.
"""

from __future__ import annotations

from typing import Any


class SynthError(Exception):
    """Base class of every error synth raises on purpose."""


class ProblemFileError(SynthError, ValueError):
    """A problem file (or problem data) is invalid.

    Attributes
    ----------
    path : str
        The file the error is in (``"<data>"`` for problems built in memory).
    field : str
        The offending field, dotted and indexed as in the file (``contacts[1].fixed_edge``).
    reason : str
        What is wrong and what would be valid.
    """

    def __init__(self, path: str, field: str, reason: str) -> None:
        self.path = path
        self.field = field
        self.reason = reason
        where = f"{path}: {field}" if field else path
        # "mu = nan must be finite" reads as one phrase; other reasons follow a colon
        super().__init__(f"{where} {reason}" if field and reason.startswith("= ") else f"{where}: {reason}")


class InputError(SynthError, ValueError):
    """An argument passed to a synth function is invalid: wrong shape, not finite, out of range.

    Example: a commanded velocity that is not three finite numbers.
    """


class IllPosedError(SynthError, ValueError):
    """The requested computation is not defined for this contact situation.

    Examples: the start is already at the goal, a chosen friction-cone edge has
    ``n'.e <= 0``, or two C-face normals are parallel (degenerate C-edge).
    """


class SolverError(SynthError, RuntimeError):
    """A numerical solver failed, did not converge, or returned an inaccurate answer.

    Attributes
    ----------
    solver : str
        Name of the backend.
    status : str
        What went wrong.
    problem : Any
        The problem data that was being solved (for investigation).
    result : Any
        The raw solver result, if any.
    """

    def __init__(self, solver: str, status: str, problem: Any = None, result: Any = None) -> None:
        self.solver = solver
        self.status = status
        self.problem = problem
        self.result = result
        super().__init__(f"solver {solver!r}: {status}")


class InfeasibleError(SynthError, ValueError):
    """No command meets the requested constraints (for instance the whole uncertainty set).

    Attributes
    ----------
    largest : dict | None
        The largest uncertainty (same keys as the problem's ``[uncertainty]``) that can be met,
        when it was computed.
    command : Command | None
        The best command found, when there is one (e.g. one whose outcome is not unique).
    """

    def __init__(self, message: str, largest: dict[str, Any] | None = None, command: Any = None) -> None:
        self.largest = largest
        self.command = command
        super().__init__(message)
