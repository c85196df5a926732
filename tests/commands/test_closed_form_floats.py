"""The plain-float closed form (closed_form_scalars, the control-rate path of Controller.command) is the closed form
at the contact state (closed_form_from_state), bit for bit, on random one- and two-contact states."""

from __future__ import annotations

import numpy as np
import pytest

from synth.commands.closed_form import closed_form_from_state, closed_form_scalars
from synth.errors import SynthError
from tests.forward.states import random_state


def _both(state, p2, speed, push, beta, tol):  # type: ignore[no-untyped-def]
    """(closed_form_scalars, closed_form_from_state) of one case, each a Command or the SynthError it raised."""
    pose = state.pose
    gs = tuple(g.scalars for g in state.contacts)
    out = []
    for f in (lambda: closed_form_scalars(gs, (pose.x, pose.y, state.rho * pose.phi), tuple(map(float, p2)),
                                          speed, push, beta, tol=tol),
              lambda: closed_form_from_state(state, p2, speed, push, beta, tol=tol, predict=False)):
        try:
            out.append(f())
        except SynthError as e:
            out.append(e)
    return out


@pytest.mark.parametrize("K", [1, 2])
def test_plain_float_closed_form_is_the_state_closed_form_bit_for_bit(K: int) -> None:
    """On 300 random states (random goals, speeds, pushes and Prop. 8 weights; some goals within tol of the start),
    the same v_c, v_t, v_f, modes, method and details, or the same error with the same message."""
    rng = np.random.default_rng(40 + K)
    commands = errors = 0
    for i in range(300):
        st = random_state(rng, K)
        p1 = np.array([st.pose.x, st.pose.y, st.rho * st.pose.phi])
        p2 = p1 + (rng.normal(size=3) * 10.0 ** rng.uniform(-3, 1) if i % 10 else rng.normal(size=3) * 1e-13)
        speed, push = (float(x) for x in 10.0 ** rng.uniform(-2, 2, size=2))
        beta = (float(rng.uniform(0.1, 3.0)), float(rng.uniform(0.1, 3.0)))
        tol = 1e-12 if i % 7 else 1e-3
        a, b = _both(st, p2, speed, push, beta, tol)
        if isinstance(b, SynthError):
            assert type(a) is type(b) and str(a) == str(b)
            errors += 1
            continue
        assert not isinstance(a, SynthError), a
        for name in ("v_c", "v_t", "v_f"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert (a.method, a.desired_modes, a.predicted, a.solver) == (b.method, b.desired_modes, None, b.solver)
        assert a.details.keys() == b.details.keys()
        for k, v in b.details.items():
            np.testing.assert_array_equal(np.asarray(a.details[k]), np.asarray(v))
        commands += 1
    assert commands >= 200 and errors >= 20
