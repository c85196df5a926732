"""QP backends: a registry of solve functions, ``solve(CommandQP, tol) -> (x or None, SolverInfo)``.

``daqp`` (the default: dense, exact, active-set; :mod:`.daqp_`) is called directly; every other name is a
qpsolvers backend (:mod:`.qpsolvers_`). Each answer passes the same KKT check
(:func:`synth.commands.qp.kkt.checked`). A new backend is one file with a ``solve`` function and one line in
:data:`NATIVE`. :func:`stacked` gives the backends that take daqp's stacked arrays directly (the control-rate
path of the nominal QP).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from synth._types import Array
from synth.commands.qp.backends import daqp_, qpsolvers_
from synth.commands.qp.build import CommandQP
from synth.commands.result import SolverInfo
from synth.errors import SolverError

#: Default backend: dense, active-set, exact.
DEFAULT_SOLVER = daqp_.NAME

Backend = Callable[[CommandQP, float], tuple[Array | None, SolverInfo]]

#: Backends synth calls directly (name -> solve); any other name goes through qpsolvers.
NATIVE: dict[str, Backend] = {daqp_.NAME: daqp_.solve}

#: Backends that solve the stacked form ``bl <= C x <= bu`` directly (:func:`daqp_.solve_stacked`).
STACKED = {daqp_.NAME: daqp_.solve_stacked}


def backend(name: str | None) -> Backend:
    """The solve function of backend ``name`` (None: :data:`DEFAULT_SOLVER`).

    Raises SolverError naming the installed backends when ``name`` is neither native nor installed in qpsolvers.
    """
    key = DEFAULT_SOLVER if name is None else name
    if key in NATIVE:
        return NATIVE[key]
    installed = qpsolvers_.available()
    if key not in installed:
        raise SolverError(key, f"not available; installed QP backends: {', '.join(installed)} "
                          f"(install another with pip, e.g. `pip install qpsolvers[{key}]`)")
    return functools.partial(qpsolvers_.solve, name=key)


def stacked(name: str | None) -> Callable[..., tuple[Array | None, list[float] | None, SolverInfo]] | None:
    """The stacked-form solver of backend ``name`` (None: the default), or None when it has none."""
    return STACKED.get(DEFAULT_SOLVER if name is None else name)


def solve_qp(qp: CommandQP, solver: str | None = None, *, tol: float = 1e-6) -> tuple[Array | None, SolverInfo]:
    """Solve ``qp`` with backend ``solver`` (default daqp) and check the answer against its KKT conditions.

    Returns ``(x, info)``; ``x`` is ``None`` when the backend reports the QP infeasible.

    Raises
    ------
    SolverError
        Unknown or uninstalled backend, a backend failure other than infeasibility, or a solution whose
        residuals exceed ``tol`` (scaled).
    """
    return backend(solver)(qp, tol)
