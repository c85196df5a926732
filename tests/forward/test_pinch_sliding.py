"""Two sliding contacts on nearly one normal line (a pinch or a stack with a small lateral offset ``e``): their
sliding motion is found (docs/testing.md, sixth round, D3: it was lost, ``predict`` answered ``none``).

The solution is computed here independently: both contacts touching and sliding, ``B (v_o - v_c) = G lam_n`` with
``G = [n'_k -+ mu_k v_f_k]`` and ``n'_k . v_o = 0``, one 5 x 5 linear system; it is a valid motion when both normal
forces are positive and each slip has the sense assumed, and ``predict`` must report it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import synth
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose


def state(angles: list[float], arms: list[list[float]], mus: list[float]) -> ContactState:
    """Two type-B contacts with normals at ``angles`` and arms ``r_k``, ``B = I``, ``rho = 0.8``."""
    cs = tuple(ContactGeometry("B", np.array([math.cos(a), math.sin(a)]), a, 0.0, 0.0, -np.array(r), np.array(r),
                               0.5, 1.0, 0.8, m) for a, r, m in zip(angles, arms, mus, strict=True))
    return ContactState(cs, np.eye(3), Pose(0.0, 0.0, 0.0), 0.8)


def slide_slide(st: ContactState, v_c: np.ndarray, senses: tuple[int, int]) -> tuple[np.ndarray, bool]:
    """The velocity of both contacts touching and sliding in ``senses``, and whether it is a valid motion."""
    N, F, mu = np.asarray(st.N), np.asarray(st.F), np.asarray(st.mu)
    G = np.stack([N[:, k] - senses[k] * mu[k] * F[:, k] for k in range(2)], axis=1)
    K = np.zeros((5, 5))
    K[:3, :3], K[:3, 3:], K[3:, :3] = np.eye(3), -G, N.T
    x = np.linalg.solve(K, np.concatenate([v_c, np.zeros(2)]))
    v, lam_n = x[:3], x[3:]
    return v, bool(np.all(lam_n > 1e-3) and np.all(np.sign(F.T @ v) == np.array(senses)))


CASES = {
    "stack, e = 1e-7, mu 0.4 / 0.6": ([math.pi / 2, math.pi / 2], [[0.4, 0.7], [0.3999999, 0.39999999999999997]],
                                      [0.4, 0.6000000000000001],
                                      [7.902471014761286, -11.573513357028666, 9.546562369474703]),
    "frictionless pinch, e = 1e-4": ([math.pi / 2, -math.pi / 2], [[0.4, 0.7], [0.39990000000000003, 0.4]],
                                     [0.0, 0.0], [-0.8255503549532023, 1.000274326287939, -0.2776263640741798]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_sliding_motion_of_two_contacts_on_nearly_one_line_is_found(name: str) -> None:
    """The independently computed sliding motion is valid, and predict (auto and reference) reports a solution at
    that velocity, to 1e-6 of its size (the system's condition is about 1e8: so is the loss of digits)."""
    angles, arms, mus, v = CASES[name]
    st, v_c = state(angles, arms, mus), np.array(v)
    found = [slide_slide(st, v_c, (a, b)) for a in (1, -1) for b in (1, -1)]
    valid = [vel for vel, ok in found if ok]
    assert valid, name  # the test's own premise
    for method in ("auto", "reference"):
        pred = synth.predict(st, v_c, method=method)
        size = float(np.abs(valid[0]).max())
        assert any(float(np.abs(s.v_o - valid[0]).max()) <= 1e-6 * size for s in pred.solutions), pred.status


@pytest.mark.parametrize("name", list(CASES))
def test_the_pinch_cases_have_a_valid_sliding_motion(name: str) -> None:
    """The premise of the xfail above, kept as a passing test: each case has a valid slide/slide motion."""
    angles, arms, mus, v = CASES[name]
    st, v_c = state(angles, arms, mus), np.array(v)
    assert any(ok for _, ok in (slide_slide(st, v_c, (a, b)) for a in (1, -1) for b in (1, -1)))
