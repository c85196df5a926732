"""A non-finite solution is refused as the other failed KKT checks are: a SolverError that names the backend and
carries the problem for investigation."""

from __future__ import annotations

import math

import pytest

from synth.commands.qp.kkt import checked
from synth.errors import SolverError


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_refused_non_finite_solution_names_its_backend_and_carries_its_problem(bad: float) -> None:
    """The error's solver is the backend's name, its status says what is wrong with which x, and its problem is the
    QP that was solved (the same attributes as an inaccurate solution's error)."""
    problem = object()
    with pytest.raises(SolverError) as exc:
        checked("daqp", (0.0, 0.0, 0.0), 1.0, [1.0, bad], 0.0, None, 1e-9, problem, pscale=1.0)
    assert exc.value.solver == "daqp" and exc.value.problem is problem
    assert exc.value.status.startswith("non-finite solution x = [1.0, ") and str(bad) in exc.value.status
    with pytest.raises(SolverError) as inexact:
        checked("daqp", (1.0, 0.0, 0.0), 1.0, [1.0, 2.0], 0.0, None, 1e-9, problem, pscale=1.0)
    assert inexact.value.solver == "daqp" and inexact.value.problem is problem
