"""When the exact mu breakpoints are complete (synth.certify.breakpoints.breakpoints_complete): a part pinched on one
line of action, or in a corner with its wall contact at floor level, has a mode system that is singular for every
mu, its solution set changes where no mode condition has a root, and the mu interval is then sampled, not exact."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from synth._types import Array
from synth.certify.breakpoints import breakpoints_complete, mu_breakpoints
from synth.certify.margins import MU_MAX, desired_solution, mu_interval
from synth.forward import predict
from synth.geometry.contact import ContactGeometry
from synth.geometry.state import ContactState
from synth.model.problem import Pose
from tests.certify.test_breakpoints import _states

#: A pinch found by a random scan: floor and ceiling contacts on the vertical line x = X (normals +-y), this damping
#: and command; its solution set changes inside [0.700, 0.702] with no breakpoint within 1e-3 of it.
X = 0.023643249400513433
B = np.array([[2.7824638053296575, 1.591090006651537, 0.21462452451112451],
              [1.591090006651537, 1.607238281136464, 0.5309191366036279],
              [0.21462452451112451, 0.5309191366036279, 0.8571252086744334]])
V = np.array([0.02842224131579679, 0.5467129866124469, -0.7364540870016669])


def _contact(psi: float, point: tuple[float, float], scale: float = 1.0) -> ContactGeometry:
    """A type-B contact with normal angle ``psi`` at ``point`` (times ``scale``), the reference point at the origin,
    rho = ``scale``."""
    n, c = np.array([math.cos(psi), math.sin(psi)]), scale * np.array(point)
    return ContactGeometry("B", n, psi, 0.0, 0.0, c, -c, 0.5, scale, scale, 0.5)


def _state(points: list[tuple[float, tuple[float, float]]], damping: Array | None = None,
           scale: float = 1.0) -> ContactState:
    cs = tuple(_contact(psi, p, scale) for psi, p in points)
    return ContactState(cs, np.eye(3) if damping is None else damping, Pose(0.0, 0.0, 0.0), scale)


def _pinch(offset: float = 0.0, damping: Array | None = None, scale: float = 1.0) -> ContactState:
    """Floor contact at (X, -1), ceiling contact at (X + offset, 1): one line of action when ``offset = 0``."""
    return _state([(math.pi / 2, (X, -1.0)), (-math.pi / 2, (X + offset, 1.0))], damping, scale)


def _outcome(state: ContactState, v_c: Array, mu: float) -> tuple[str, tuple[tuple[str, ...], ...]]:
    p = predict(replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts)), v_c)
    return p.status, tuple(sorted(tuple(s.modes) for s in p.solutions))


def test_a_pinched_part_changes_its_solutions_where_no_mode_condition_has_a_root() -> None:
    """On the pinch, the forward model's solution set changes between mu = 0.700 and 0.702 (a scan of 81 points),
    no breakpoint lies within 1e-3 of that change, and the breakpoints are reported incomplete."""
    state = _pinch(damping=B)
    grid = np.linspace(0.69, 0.71, 81)
    outs = [_outcome(state, V, mu) for mu in grid]
    changes = [(a, b) for a, b, oa, ob in zip(grid, grid[1:], outs, outs[1:], strict=False) if oa != ob]
    assert changes, "the pinch's solution set no longer changes near mu = 0.7"
    bps = np.array(mu_breakpoints(state, V, 1.6))
    a, b = changes[0]
    assert not np.any((bps >= a - 1e-3) & (bps <= b + 1e-3)), (a, b, bps)
    assert not breakpoints_complete(state, 1.6)


def test_the_mu_interval_of_a_pinched_part_is_sampled_and_holds_where_it_says() -> None:
    """mu_interval on the pinch says 'sampled' (not exact); moved off the common line of action by 0.3 it says exact.
    The pinch's interval where (slide-, slide-) exists holds on a 201-point scan of it and fails just beyond an end
    that is inside (0, MU_MAX)."""
    modes = ("slide-", "slide-")

    def exists(st: ContactState) -> bool:
        return desired_solution(predict(st, V), modes) is not None

    (lo, hi), exact = mu_interval(_pinch(damping=B), V, exists, 0.69)
    assert not exact
    assert lo < 0.69 < hi < MU_MAX
    for mu in np.linspace(lo, hi, 201):
        assert modes in _outcome(_pinch(damping=B), V, mu)[1], mu
    assert modes not in _outcome(_pinch(damping=B), V, hi + 1e-6)[1]
    _, exact_off = mu_interval(_pinch(0.3, damping=B), V, exists, 0.69)
    assert exact_off


@pytest.mark.parametrize("points, complete", [
    ([(math.pi / 2, (0.0, -1.0)), (-math.pi / 2, (0.0, 1.0))], False),   # pinched on one line
    ([(math.pi / 2, (0.0, -1.0)), (-math.pi / 2, (0.3, 1.0))], True),    # off the line
    ([(math.pi / 2, (0.5, -0.5)), (0.0, (-0.5, -0.5))], False),          # box in a corner, wall contact at floor level
    ([(0.0, (-0.5, -0.5)), (math.pi / 2, (0.5, -0.5))], False),          # ... the contacts in the other order
    ([(math.pi / 2, (0.5, -0.5)), (0.0, (-0.5, -0.3))], True),           # ... raised by 0.2
    ([(math.pi / 2, (0.5, -0.5)), (math.pi / 2, (-0.5, -0.5))], True),   # box on a table
])
def test_a_contact_normal_through_the_other_contact_point_makes_the_breakpoints_incomplete(
        points: list[tuple[float, tuple[float, float]]], complete: bool) -> None:
    """A second contact whose normal line passes through the first contact's point makes (stick, slide) singular
    for every mu (sticking at a point leaves only the rotation about it, which that normal does not see); a box
    on a table or a contact off that line leaves every system regular but at isolated mu."""
    assert breakpoints_complete(_state(points), MU_MAX) is complete


@pytest.mark.parametrize("offset, complete", [(0.0, False), (1e-9, False), (1e-6, False), (1e-5, False),
                                              (1e-4, True), (0.05, True), (0.3, True)])
def test_a_nearly_pinched_part_counts_as_pinched_within_the_margin(offset: float, complete: bool) -> None:
    """The (slide, slide) systems' smallest normalized singular value grows like offset^2 off the common line of
    action: up to 1e-6 below the forward model's own singularity test (1e-9 |Wh|_1), at 1e-5 inside the margin of
    three orders above it (still counted as pinched), from 1e-4 on regular everywhere."""
    assert breakpoints_complete(_pinch(offset, damping=B), MU_MAX) is complete


@pytest.mark.parametrize("b_scale", [1e-9, 1e-3, 1.0, 1e4, 1e9])
@pytest.mark.parametrize("length", [1e-9, 1e-2, 1.0, 1e3, 1e9])
def test_completeness_is_invariant_to_the_scale_of_damping_and_lengths(b_scale: float, length: float) -> None:
    """Scaling B and every length (contact points and rho together) changes no mode system's regularity."""
    for offset, complete in [(0.0, False), (0.3, True)]:
        assert breakpoints_complete(_pinch(offset, damping=b_scale * B, scale=length), MU_MAX) is complete


def test_random_one_and_two_contact_states_are_almost_all_complete() -> None:
    """Random states are regular but at isolated mu with probability one; the margin flags at most a few percent
    of 120 (nearly singular by chance), and every one- and two-contact state of the breakpoint scan test is
    complete (so that test checks complete breakpoints)."""
    flagged = sum(not breakpoints_complete(s, 1.6) for s, _ in _states(2, 120))
    assert flagged <= 6
    assert all(breakpoints_complete(s, 1.6) for s, _ in _states(1, 12))
