"""Edge cases of the KKT check's primal scale: no variables, and the scale the error message states."""

from __future__ import annotations

import numpy as np
import pytest

from synth.commands.qp.kkt import checked, primal_scale
from synth.errors import SolverError


def test_a_problem_without_variables_has_the_right_hand_sides_as_primal_scale() -> None:
    """With no variables (``x`` empty) the residual is ``-rhs``: its scale is ``|rhs|_inf`` (0 without rows),
    whatever the rows' coefficients."""
    assert primal_scale(np.zeros((2, 0)), np.array([0.5, -3.0]), []) == 3.0
    assert primal_scale(np.zeros((0, 0)), np.zeros(0), []) == 0.0


@pytest.mark.parametrize(("pscale", "shown"), [(0.0, "1"), (0.5, "1"), (2.5, "2.5")])
def test_the_error_states_the_primal_tolerance_it_applied(pscale: float, shown: str) -> None:
    """A refused solution's message gives the primal residual's scale max(1, pscale), the one the test used."""
    with pytest.raises(SolverError, match=rf"tolerance 1e-06 x {shown} for the primal residual"):
        checked("t", (1.0, 0.0, 0.0), 1.0, [0.0], 0.0, None, 1e-6, None, pscale=pscale)
