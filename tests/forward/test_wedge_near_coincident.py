"""Two sticking contacts whose points are ``e`` apart can wedge the part (``v_o = 0``, forces ``~ |B v_c| / e``):
the forward model finds that solution whenever it exists, however small ``e`` is down to 1e-7.

The oracle is an LP (scipy's HiGHS) on the contact state's own ``N``, ``F``, ``mu`` and ``B``, sharing no code with
the forward model: ``v_o = 0`` with both contacts sticking exists exactly when some ``lam`` in the friction cones
balances the command, ``N lam_n + F lam_t = -B v_c``. Cases are decided with a margin: "wedges" when a balancing
``lam`` lies strictly inside the cones (``|lam_t| <= 0.999 mu lam_n``, ``lam_n`` at least ``1e-3 |B v_c|``), "does
not wedge" when none lies even in the cones widened by 0.1 %; the cases between are not judged.

Before the assignment's rank was judged on its rows, the stick/stick system's ``e^2``-small singular value was below
the tolerance for ``e < 3e-5``, the wedge was dropped and a lone sliding motion was reported ``unique``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import synth
from synth._types import Array
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose


def two_contacts(angles: list[float], arms: list[Array], mus: list[float], B: Array, rho: float) -> ContactState:
    """A state of two type-B contacts with normals at ``angles``, arms ``r_k = (x, y) - c_k``, at pose 0."""
    cs = tuple(ContactGeometry("B", np.array([math.cos(a), math.sin(a)]), a, 0.0, 0.0, -np.asarray(r),
                               np.asarray(r), 0.5, 1.0, rho, m) for a, r, m in zip(angles, arms, mus, strict=True))
    return ContactState(cs, B, Pose(0.0, 0.0, 0.0), rho)


def wedges(st: ContactState, v_c: Array, shrink: float, floor: float) -> bool:
    """Whether ``N lam_n + F lam_t = -B v_c`` has a solution with ``lam_n >= floor`` and
    ``|lam_t| <= shrink mu lam_n`` (HiGHS)."""
    N, F, mu = np.asarray(st.N), np.asarray(st.F), np.asarray(st.mu)
    K = N.shape[1]
    rows = []
    for k in range(K):
        for sg in (1.0, -1.0):
            a = np.zeros(2 * K)
            a[k], a[K + k] = -shrink * mu[k], sg
            rows.append(a)
    res = linprog(np.zeros(2 * K), A_ub=np.array(rows), b_ub=np.zeros(2 * K), A_eq=np.hstack([N, F]),
                  b_eq=-np.asarray(st.damping) @ v_c, bounds=[(floor, None)] * K + [(None, None)] * K, method="highs")
    return res.status == 0


def has_wedge(pred: synth.Prediction, st: ContactState, v_c: Array) -> bool:
    """A (stick, stick) solution at rest whose forces balance the command and lie in the cones (checked here)."""
    N, F, mu = np.asarray(st.N), np.asarray(st.F), np.asarray(st.mu)
    Bv = np.asarray(st.damping) @ v_c
    for s in pred.solutions:
        if s.modes != ("stick", "stick"):
            continue
        lam_n, lam_t = np.asarray(s.lam_n), np.asarray(s.lam_t)
        scale = max(float(np.linalg.norm(Bv)), float(np.abs(lam_n).max()))
        assert float(np.abs(s.v_o).max()) <= 1e-9 * float(np.abs(v_c).max())
        assert float(np.linalg.norm(N @ lam_n + F @ lam_t + Bv)) <= 1e-6 * scale
        assert np.all(lam_n >= -1e-9 * scale) and np.all(np.abs(lam_t) <= mu * lam_n + 1e-9 * scale)
        return True
    return False


def the_audit_state() -> tuple[ContactState, Array]:
    """The audit's case: normals 156 degrees apart, contact points 1e-5 apart, anisotropic damping."""
    angles = [0.7411961856684185, 3.4707012547036618]
    arms = [np.array([0.6403529606208073, 0.7411375718716396]), np.array([0.6403443849655004, 0.7411316989671751])]
    B = np.array([[75.68378712103792, -116.44729335875229, -74.18057585241964],
                  [-116.44729335875229, 186.99402423094713, 117.64309463237136],
                  [-74.18057585241964, 117.64309463237136, 75.56631099809047]])
    st = two_contacts(angles, arms, [0.7935957605840049, 1.0695947608556204], B, 0.38095439109407536)
    return st, np.array([1.2716065755226402, -1.9808378640345488, -0.7187510256039186])


@pytest.mark.parametrize("method", ["auto", "reference"])
def test_the_wedge_of_contacts_1e_5_apart_is_found_and_the_outcome_is_not_unique(method: str) -> None:
    """The LP finds a wedge with forces about 1.5e5 |B v_c|; the forward model reports it beside the sliding
    motion (it used to say "unique" with the sliding motion alone)."""
    st, v = the_audit_state()
    assert wedges(st, v, 0.999, 1e-3 * float(np.linalg.norm(np.asarray(st.damping) @ v)))
    pred = synth.predict(st, v, method=method)
    assert pred.status == "ambiguous"
    assert has_wedge(pred, st, v)
    assert any(s.modes == ("slide-", "slide-") for s in pred.solutions)


@pytest.mark.parametrize("seed", range(12))
def test_a_wedge_exists_exactly_when_the_forward_model_reports_it(seed: int) -> None:
    """Random pairs of contacts with normals 130-230 degrees apart and points e = 1e-3 .. 1e-7 apart, random
    friction, damping and command: where the LP says the part wedges (with margin) the prediction holds a verified
    wedge; where it says it cannot, no (stick, stick) solution is reported."""
    rng = np.random.default_rng(seed)
    judged = 0
    for _ in range(10):
        a0 = float(rng.uniform(0, 2 * math.pi))
        angles = [a0, a0 + math.pi + float(rng.uniform(-0.85, 0.85))]
        r0 = rng.normal(size=2)
        e = 10.0 ** float(rng.uniform(-7, -3))
        d = rng.normal(size=2)
        arms = [r0, r0 + e * d / np.linalg.norm(d)]
        A = rng.normal(size=(3, 3))
        B = A @ A.T + 0.1 * np.eye(3)
        st = two_contacts(angles, arms, list(rng.uniform(0.2, 1.2, size=2)), B, float(rng.uniform(0.3, 1.5)))
        v = rng.normal(size=3)
        fl = 1e-3 * float(np.linalg.norm(B @ v))
        yes, no = wedges(st, v, 0.999, fl), not wedges(st, v, 1.001, 0.0)
        if not (yes or no):
            continue
        judged += 1
        assert has_wedge(synth.predict(st, v), st, v) == yes, (seed, e)
    assert judged >= 5


@pytest.mark.parametrize(("b_scale", "l_scale"), [(1e-9, 1.0), (1e9, 1.0), (1.0, 1e-9), (1.0, 1e9), (1e9, 1e-9)])
def test_the_wedge_is_found_whatever_the_units_of_damping_and_length(b_scale: float, l_scale: float) -> None:
    """The audit's state with B scaled by 1e-9 .. 1e9 and every length (arms, rho) by 1e-9 .. 1e9: the same
    outcome (the wedge beside the sliding motion), the sliding velocity scaled as v_c is (unchanged here)."""
    st, v = the_audit_state()
    base = synth.predict(st, v)
    cs = tuple(ContactGeometry(g.type, g.n, g.psi, g.D * l_scale, g.gap * l_scale, np.asarray(g.c) * l_scale,
                               np.asarray(g.r) * l_scale, g.edge_param, g.edge_length * l_scale, g.rho * l_scale, g.mu)
               for g in st.contacts)
    scaled = ContactState(cs, np.asarray(st.damping) * b_scale, st.pose, st.rho * l_scale)
    pred = synth.predict(scaled, v)
    assert pred.status == base.status == "ambiguous"
    assert has_wedge(pred, scaled, v)
    slide = [s for s in pred.solutions if s.modes == ("slide-", "slide-")]
    ref = [s for s in base.solutions if s.modes == ("slide-", "slide-")]
    assert len(slide) == len(ref) == 1 and np.allclose(slide[0].v_o, ref[0].v_o, rtol=1e-6, atol=1e-9)
