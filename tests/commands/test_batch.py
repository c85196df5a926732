"""The vectorized nominal one-contact path agrees with the single-call QP."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import IllPosedError
from synth.commands.qp.batch import ContactArrays, synthesize_many
from synth.commands.synthesize import synthesize
from synth.geometry.state import contact_state

from ..strategies import SETTINGS, scenarios


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 60})
@given(st.lists(scenarios(n_contacts=1), min_size=1, max_size=6), st.integers(0, 2**31))
def test_batch_agrees_with_single_call_qp(scs, seed):
    """synthesize_many equals synthesize(problem, nominal=True) to 1e-9 on random problems and SPD B."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    B = Q @ np.diag(rng.uniform(0.3, 3.0, 3)) @ Q.T
    probs = [replace(s.problem, damping=B) for s in scs]
    states = [contact_state(p) for p in probs]
    ca = ContactArrays.from_states(states)
    p2 = np.array([p.p2 for p in probs])
    v_c, ok = synthesize_many(ca, p2, speed=1.0, push=1.0, damping=B)
    for i, p in enumerate(probs):
        try:
            ref = synthesize(p, nominal=True, predict=False).v_c
        except IllPosedError:
            assert not ok[i]
            continue
        assert ok[i]
        assert np.linalg.norm(v_c[i] - ref) <= 1e-9 * max(1.0, float(np.linalg.norm(ref)))


def test_batch_flags_goal_rows():
    """A row already at its goal is flagged and NaN."""
    from synth import load_problem

    pr = load_problem("problems/peg-at-chamfer.toml")
    st_ = contact_state(pr)
    ca = ContactArrays.from_states([st_, st_])
    p2 = np.array([pr.p2, pr.p1])
    v_c, ok = synthesize_many(ca, p2, speed=pr.command.speed, push=pr.command.push, damping=pr.damping)
    assert ok.tolist() == [True, False] and np.isnan(v_c[1]).all()
    assert np.allclose(v_c[0], synthesize(pr, nominal=True, predict=False).v_c, atol=1e-9)
