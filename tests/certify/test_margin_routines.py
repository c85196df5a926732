"""The margin routines on cases whose answer is known exactly: friction reserves of sticking contacts, sliding
speeds in the intended sense, intervals and boxes of predicates given in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synth.certify.margins import box_radius, interval_around, margins, margins_from_state
from synth.commands.closed_form import closed_form_command
from synth.geometry.desired import desired_velocity
from synth.geometry.state import contact_state

from ..strategies import box_problem, rot

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _corner(goal, mu=0.3, phi=0.3):
    """A 1 x 0.5 box standing on its corner 0 (at the origin) on the table, tilted by ``phi``; ``goal`` maps the
    start to the goal."""
    v0 = rot(phi) @ np.array([-0.5, -0.25])
    start = (float(-v0[0]), float(-v0[1]), phi)
    return box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}], start,
                       goal(start), mu=mu)


def _pivot(a):
    """The goal reached by rotating the start by ``a`` about the contact point (the origin): a sticking contact."""

    def goal(s):
        p = rot(a) @ np.array([s[0], s[1]])
        return (float(p[0]), float(p[1]), s[2] + a)

    return goal


@pytest.mark.parametrize("k", [0.15, -0.15, 0.0])
def test_stick_friction_margin_is_the_coulomb_reserve_in_either_tangential_sense(k):
    """A sticking contact holding the reaction lam_n n' + lam_t v_f with lam_n = 2 and lam_t = 2k has the friction
    reserve mu lam_n - |lam_t| = 0.6 - 2|k|, whichever the sense of the tangential force."""
    pr = _corner(_pivot(0.2))
    st = contact_state(pr)
    g = st.contacts[0]
    v_t = desired_velocity(st.contacts, pr.p1, pr.p2, 0.3)
    # the object moves at v_t when B (v_c - v_t) + lam_n n' + lam_t v_f = 0
    v_c = v_t - np.linalg.solve(st.damping, g.n_prime + k * g.v_f) * 2.0
    m = margins_from_state(st, v_c, ("stick",))
    assert m.holds and m.exists and m.unique
    assert m.stick_friction_margin == pytest.approx(0.3 * 2.0 - abs(2.0 * k), abs=1e-12)
    assert m.min_normal_force == pytest.approx(2.0, abs=1e-12)
    assert m.sliding_speed_margin == math.inf


@pytest.mark.parametrize(("dx", "mode"), [(0.8, "slide+"), (-0.8, "slide-")])
def test_sliding_margin_is_the_speed_in_the_intended_sense(dx, mode):
    """The closed form slides the corner toward the goal at |v_t| = speed: its sliding-speed margin is that speed
    (positive) in both senses, and no sticking contact means an infinite friction reserve."""
    pr = _corner(lambda s: (s[0] + dx, s[1], s[2]))
    cmd = closed_form_command(pr)
    assert cmd.desired_modes == (mode,)
    m = margins(pr, cmd.v_c)
    g = contact_state(pr).contacts[0]
    # a pure slide along the table: the contact point moves at v_t's translation, |v_f . v_t| = speed
    assert abs(float(g.v_f @ cmd.v_t)) == pytest.approx(pr.command.speed, rel=1e-9)
    assert m.holds and m.sliding_speed_margin == pytest.approx(pr.command.speed, rel=1e-9)
    assert m.stick_friction_margin == math.inf


def test_a_command_sliding_the_wrong_way_has_a_negative_sliding_margin():
    """Judged against slide+, a command that slides the contact in the minus sense has no desired solution,
    and against slide- the same command's margin is its (positive) speed."""
    pr = _corner(lambda s: (s[0] - 0.8, s[1], s[2]))
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    wrong = margins_from_state(st, cmd.v_c, ("slide+",))
    assert not wrong.holds and not wrong.exists and math.isnan(wrong.sliding_speed_margin)
    assert all(math.isnan(x) for x in wrong.mu_interval + wrong.mu_interval_exists)
    right = margins_from_state(st, cmd.v_c, ("slide-",))
    assert right.sliding_speed_margin > 0


@pytest.mark.parametrize(("pred", "want"), [
    (lambda x: 0.0 < x < 10.0, (0.0, 10.0)),      # fails exactly at both search limits
    (lambda x: 0.0 < x <= 10.0, (0.0, 10.0)),     # fails at the lower limit only
    (lambda x: 0.0 <= x < 10.0, (0.0, 10.0)),     # fails at the upper limit only
    (lambda x: 2.0 < x < 4.0, (2.0, 4.0)),        # open at breakpoints inside
])
def test_interval_ends_hold_and_lie_within_the_tolerance_of_the_true_ends(pred, want):
    """Every end returned holds, and lies within the bisection tolerance (1e-12 x 10) of the true end, even
    when the predicate fails at the search limits themselves."""
    lo, hi = interval_around(pred, 3.0, 0.0, 10.0, [2.0, 4.0])
    assert pred(lo) and pred(hi)
    assert abs(lo - want[0]) <= 1e-11 and abs(hi - want[1]) <= 1e-11


def test_interval_stops_at_the_first_failing_piece_not_the_last():
    """A predicate that fails on a piece and holds again beyond it gives the interval up to that piece only."""
    lo, hi = interval_around(lambda x: not (5.0 < x < 6.0) and not (1.0 <= x <= 1.5), 3.0, 0.0, 10.0,
                             [1.0, 1.5, 5.0, 6.0])
    assert 1.5 < lo <= 1.5 + 1e-11
    assert hi == 5.0


def test_interval_tolerance_is_relative_to_the_search_range():
    """With a coarse relative tolerance the open end is within that tolerance times max(1, |lo|, |hi|)."""
    lo, hi = interval_around(lambda x: x < 70.0, 3.0, 0.0, 100.0, [70.0], rel_tol=1e-6)
    assert lo == 0.0 and 70.0 - 1e-4 <= hi < 70.0
    assert 70.0 - hi > 1e-9  # the coarse tolerance stops the bisection early: it is not run to round-off


@pytest.mark.parametrize("half", [0.05, 0.37, 0.81])
def test_box_radius_is_the_half_width_of_a_box_region_never_above(half):
    """The largest box inside the box region |x|_inf < half: the radius holds and is within the tolerance."""

    def ok(x):
        return float(np.max(np.abs(x))) < half

    r = box_radius(ok, 2, 1.0, 1e-9)
    assert ok(np.array([r, r])) and ok(np.array([-r, r]))
    assert half - 1e-8 <= r < half


def test_box_radius_of_a_region_failing_at_the_origin_is_zero():
    """A predicate that fails arbitrarily close to the nominal point gives radius zero."""
    assert box_radius(lambda x: float(np.max(np.abs(x))) == 0.0, 2, 1.0, 1e-9) == pytest.approx(0.0, abs=1e-8)


def test_box_radius_of_an_asymmetric_region_is_set_by_its_nearest_side():
    """A region that reaches 0.6 to the right but 0.25 to the left allows the box [-0.25, 0.25]."""
    r = box_radius(lambda x: -0.25 < float(x[0]) < 0.6 and abs(float(x[1])) < 0.9, 2, 1.0, 1e-9)
    assert 0.25 - 1e-8 <= r < 0.25


def test_box_radius_without_dimensions_is_the_search_range():
    """No uncertain parameter: the box is the whole range."""
    assert box_radius(lambda x: False, 0, 0.7, 1e-9) == 0.7
