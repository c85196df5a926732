"""Outcome changes along mu whose only breakpoint is one particular mode condition (synth.certify.breakpoints).

Most changes of the forward model's solution set are roots of two twin conditions (a stick cone row and the
sliding speed of the assignment with that contact sliding, a jam facet and the zero velocity of a (slide, slide)
assignment), so dropping one of them goes unnoticed. The two below have no twin:

* an asymmetric wedge (walls not parallel): the two contacts' friction cones start to hold a squeeze between them
  at ``mu = tan(theta)``, ``theta`` the larger angle between the line joining the contact points and a normal.
  There the edge ``n'_1 + -mu v_f_1`` of the first cone enters the plane of the second contact's forces, so
  the combined friction cone jumps from a half-space to the whole space, and a jammed solution appears for
  commands on the far side of that plane without ``-B v_c`` crossing any facet: the only condition that vanishes
  is the determinant of the (slide, stick) assignment;
* a box pushed sideways on a table tips over its front edge as mu grows: the rear contact's normal force in the
  (slide, slide) assignment reaches zero, twinned only by the rear contact's normal speed in (slide, separate),
  both assignments without a sticking contact.

Each onset is located by bisection on the forward model itself, and a returned breakpoint must lie there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from synth._types import Array
from synth.certify.breakpoints import mu_breakpoints
from synth.forward import predict
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose
from tests.forward.states import box_state

#: The reflection (x, y, q) -> (x, -y, -q) (wedge) and (x, y, q) -> (-x, y, -q) (box): mirror images swap slide+
#: and slide- at every contact, so both senses are exercised.
FLIP_Y = np.diag([1.0, -1.0, -1.0])
FLIP_X = np.diag([-1.0, 1.0, -1.0])

#: How far the forward model's onset may lie from the exact root: it labels a contact separate when its force is
#: below 1e-9 of the problem's scale (and finds a jam's forces, which grow like 1/(mu - mu*) at the wedge's onset,
#: to a relative tolerance), which moves an onset by 5e-8 (box) and 2.4e-7 (mirrored wedge) here; the nearest
#: other breakpoints are more than 1e-2 away.
TOL = 1e-6


def _at_mu(state: ContactState, mu: float) -> ContactState:
    return replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts))


def _modes(state: ContactState, v_c: Array, mu: float) -> set[tuple[str, ...]]:
    return {tuple(s.modes) for s in predict(_at_mu(state, mu), v_c).solutions}


def _onset(has: Callable[[float], bool], lo: float, hi: float, tol: float = 1e-10) -> tuple[float, float]:
    """A bracket ``[a, b]`` of width <= ``tol`` with ``has(a)`` false and ``has(b)`` true, by bisection."""
    assert not has(lo) and has(hi)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if has(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def _contact(psi: float, point: tuple[float, float]) -> ContactGeometry:
    """A type-B contact with normal angle ``psi`` at ``point``, the reference point at the origin, rho = 1."""
    n, c = np.array([math.cos(psi), math.sin(psi)]), np.array(point)
    return ContactGeometry("B", n, psi, 0.0, 0.0, c, -c, 0.5, 1.0, 1.0, 0.5)


def _asymmetric_wedge(sign: float) -> ContactState:
    """Contacts at (-1, 0.3 s) on a vertical wall (normal +x) and at (1, -0.3 s) on a wall tilted by 5 degrees
    (normal at 180 - 5 s degrees), B = I: the line between the points makes atan(0.3) with the first normal and
    atan(0.3) - 5 degrees with the second."""
    cs = (_contact(0.0, (-1.0, 0.3 * sign)), _contact(math.pi - sign * math.radians(5.0), (1.0, -0.3 * sign)))
    return ContactState(cs, np.eye(3), Pose(0.0, 0.0, 0.0), 1.0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("v_c", [(0.2, 0.2, -1.0), (1.0, 0.5, -0.5)])
def test_an_asymmetric_wedge_jams_at_the_tangent_of_its_steeper_contact_angle(
        sign: float, v_c: tuple[float, float, float]) -> None:
    """Between non-parallel walls, a jammed solution (both contacts sticking, v_o = 0) exists just above
    mu = tan(atan 0.3) = 0.3 and not below it (the forward model, bisected to 1e-10), and a returned breakpoint lies
    there (both within 1e-6), although no facet of the combined friction cone passes through -B v_c."""
    state = _asymmetric_wedge(sign)
    v = FLIP_Y @ np.array(v_c) if sign < 0 else np.array(v_c)
    a, b = _onset(lambda mu: ("stick", "stick") in _modes(state, v, mu), 0.2, 0.4)
    assert a - TOL <= 0.3 <= b + TOL  # the geometry's threshold: the squeeze enters the first friction cone
    bps = np.array(mu_breakpoints(state, v, 1.0))
    assert np.any((bps >= a - TOL) & (bps <= b + TOL)), (a, b, bps)


@pytest.mark.parametrize("mirror", [False, True])
def test_a_box_pushed_sideways_tips_at_a_breakpoint(mirror: bool) -> None:
    """A box on a table (SPD damping) pushed sideways and slightly down slides on both corners for small mu and
    tips (its rear corner separates, the front one still sliding) for large mu; a returned breakpoint lies at the
    onset of the tipping found by bisecting the forward model's solutions."""
    B = np.array([[1.0, 0.2, 0.1], [0.2, 1.5, -0.3], [0.1, -0.3, 0.8]])
    v = np.array([1.0, -0.2, 0.0])
    if mirror:
        B, v = FLIP_X @ B @ FLIP_X, FLIP_X @ v
    state = box_state(0.3, damping=B)

    rear_lifted = {("slide-", "separate")} if mirror else {("separate", "slide+")}  # the rear corner separates
    assert _modes(state, v, 1.0) == {("slide-",) * 2 if mirror else ("slide+",) * 2}  # slides on both corners
    a, b = _onset(lambda mu: _modes(state, v, mu) == rear_lifted, 1.0, 3.0)
    bps = np.array(mu_breakpoints(state, v, 3.5))
    assert np.any((bps >= a - TOL) & (bps <= b + TOL)), (a, b, bps)
