"""The plain-float closed form's defaults are the documented ones: goal tolerance 1e-12 and Prop. 8 weights (1, 1)."""

from __future__ import annotations

import numpy as np
import pytest

from synth.commands.closed_form import closed_form_scalars
from synth.errors import IllPosedError
from tests.forward.states import random_state


@pytest.mark.parametrize("K", [1, 2])
def test_default_goal_tolerance_is_1e_12(K: int) -> None:
    """A goal 1e-3 away gives the command of tol=1e-12 (not refused as reached); one 1e-13 away is refused."""
    st = random_state(np.random.default_rng(3 + K), K)
    gs = tuple(g.scalars for g in st.contacts)
    p1 = (st.pose.x, st.pose.y, st.rho * st.pose.phi)
    d = np.array([0.6, -0.48, 0.64])
    far = tuple(float(a + 1e-3 * b) for a, b in zip(p1, d, strict=True))
    got = closed_form_scalars(gs, p1, far, 0.5, 0.25)
    ref = closed_form_scalars(gs, p1, far, 0.5, 0.25, (1.0, 1.0), tol=1e-12)
    np.testing.assert_array_equal(got.v_c, ref.v_c)
    near = tuple(float(a + 1e-13 * b) for a, b in zip(p1, d, strict=True))
    with pytest.raises(IllPosedError):
        closed_form_scalars(gs, p1, near, 0.5, 0.25)
