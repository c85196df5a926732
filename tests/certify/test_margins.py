"""Margins of a command, checked against brute-force searches of the uncertainty set."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from synth import load_problem
from synth.certify.margins import margins, margins_from_state
from synth.certify.scenarios import Scenario, perturb_state
from synth.commands.closed_form import closed_form_command
from synth.commands.synthesize import synthesize
from synth.forward import predict
from synth.geometry.state import contact_state

from ..strategies import box_problem, rot

ROOT = Path(__file__).resolve().parents[2]
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _corner(mu=0.3, phi=0.3, dx=0.8, dphi=0.0, speed=0.3, push=1.0):
    v0 = rot(phi) @ np.array([-0.5, -0.25])
    start = (float(-v0[0]), float(-v0[1]), phi)
    pr = box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}], start,
                     (start[0] + dx, start[1], phi + dphi), mu=mu)
    return replace(pr, command=replace(pr.command, speed=speed, push=push))


def _holds(state, v_c, modes):
    return any(tuple(s.modes) == tuple(modes) for s in predict(state, v_c).solutions)


def _with_mu(state, mu):
    return replace(state, contacts=tuple(replace(g, mu=mu) for g in state.contacts))


def _guaranteed(state, v_c, modes):
    pred = predict(state, v_c)
    return pred.status == "unique" and tuple(pred.solutions[0].modes) == tuple(modes)


def test_mu_interval_matches_brute_force_one_contact():
    """The exact friction intervals of one sliding contact (where the desired solution exists, and where it is
    the unique outcome) agree with a 4001-point scan of the forward model."""
    pr = _corner()
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    m = margins(pr, cmd.v_c)
    assert m.holds and m.methods["mu_interval"].startswith("exact")
    grid = np.linspace(0, 2.0, 4001)
    step = grid[1] - grid[0]
    for pred, iv in ((_holds, m.mu_interval_exists), (_guaranteed, m.mu_interval)):
        ok = np.array([pred(_with_mu(st, mu), cmd.v_c, cmd.desired_modes) for mu in grid])
        good = grid[ok]
        assert abs(good.min() - iv[0]) <= step + 1e-12
        if iv[1] < 2.0:
            assert abs(good.max() - iv[1]) <= step + 1e-12
        assert iv[0] <= pr.mu <= iv[1]


@pytest.mark.slow
def test_mu_interval_matches_scan_two_contacts():
    """The friction intervals of a two-contact command (exact, from the breakpoints of the mode conditions)
    agree with a scan of the forward model."""
    pr = load_problem(ROOT / "problems" / "box-on-table.toml")
    pr = replace(pr, command=replace(pr.command, speed=0.2, push=1.0))
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    m = margins_from_state(st, cmd.v_c, cmd.desired_modes)
    assert m.methods["mu_interval"].startswith("exact")
    grid = np.linspace(0, 2.0, 801)
    step = grid[1] - grid[0]
    for pred, iv in ((_holds, m.mu_interval_exists), (_guaranteed, m.mu_interval)):
        ok = np.array([pred(_with_mu(st, mu), cmd.v_c, cmd.desired_modes) for mu in grid])
        good = grid[ok]
        assert abs(good.min() - iv[0]) <= step
        assert abs(good.max() - min(iv[1], 2.0)) <= step


@pytest.mark.parametrize("which", ["normal_angle", "position"])
def test_one_contact_perturbation_margins_match_brute_force(which):
    """Largest normal-angle and position errors with a guaranteed outcome agree with a dense scan."""
    pr = _corner()
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    m = margins(pr, cmd.v_c)
    lim = math.pi / 4 if which == "normal_angle" else pr.size
    grid = np.linspace(-lim, lim, 4001)

    def ok(x):
        sc = Scenario(None, (x,), (0.0,)) if which == "normal_angle" else Scenario(None, (0.0,), (x,))
        return _guaranteed(perturb_state(st, sc), cmd.v_c, cmd.desired_modes)

    bad = [abs(x) for x in grid if not ok(x)]
    brute = min(bad) if bad else lim
    got = getattr(m, which)
    assert abs(got - brute) <= (grid[1] - grid[0]) + 1e-9, (got, brute)


@pytest.mark.slow
def test_two_contact_angle_margin_matches_grid():
    """Two contacts: the tolerated normal-angle box agrees with a 2-D grid search (infinity norm)."""
    pr = load_problem(ROOT / "problems" / "box-on-table.toml")
    pr = replace(pr, command=replace(pr.command, speed=0.3, push=1.0))
    cmd = synthesize(pr, nominal=True)
    st = contact_state(pr)
    m = margins_from_state(st, cmd.v_c, cmd.desired_modes)
    g = np.linspace(-0.6, 0.6, 121)
    bad = [max(abs(a), abs(b)) for a in g for b in g
           if not _guaranteed(perturb_state(st, Scenario(None, (a, b), (0.0, 0.0))), cmd.v_c, cmd.desired_modes)]
    brute = min(bad) if bad else 0.6
    assert abs(m.normal_angle - brute) <= (g[1] - g[0]) + 1e-9, (m.normal_angle, brute)


def test_min_normal_force_and_sliding_margin_from_forward_model():
    """Minimum normal force and sliding-speed margin are those of the forward solution in the intended modes."""
    pr = _corner()
    cmd = closed_form_command(pr)
    m = margins(pr, cmd.v_c)
    (sol,) = [s for s in cmd.predicted.solutions if tuple(s.modes) == cmd.desired_modes]
    g = contact_state(pr).contacts[0]
    assert math.isclose(m.min_normal_force, float(sol.lam_n[0]), rel_tol=1e-12)
    assert math.isclose(m.sliding_speed_margin, float(g.v_f @ sol.v_o), rel_tol=1e-12)


def test_lost_mode_gives_no_margin():
    """A command that does not produce the intended modes has holds=False."""
    pr = _corner()
    m = margins(pr, np.array([0.0, 1.0, 0.0]))  # pulls away: separates
    assert not m.holds and math.isnan(m.min_normal_force)


def test_robust_qp_margins_cover_its_uncertainty_set():
    """The robust QP's margins contain its uncertainty set; the closed form's do not."""
    from synth.model.problem import Uncertainty

    unc = Uncertainty(mu=(0.2, 0.6), normal_angle=0.02, position=0.005)
    pr = replace(_corner(speed=0.1, push=1.0), uncertainty=unc)
    qp = margins(pr, synthesize(pr).v_c)
    cf = margins(pr, closed_form_command(pr).v_c)
    assert qp.mu_interval[0] <= 0.2 and qp.mu_interval[1] >= 0.6
    assert qp.normal_angle >= 0.02 and qp.position >= 0.005
    assert cf.mu_interval[1] < 0.6


def test_interval_around_returns_the_holding_ends_of_known_intervals():
    """On predicates with a known answer the interval is exact: closed ends are kept, open ends are approached
    from the holding side, and a one-point hole stops the interval."""
    from synth.certify.margins import interval_around

    closed = interval_around(lambda x: 0.3 <= x <= 1.7, 1.0, 0.0, 10.0, [0.3, 1.7])
    assert closed == (0.3, 1.7)
    lo, hi = interval_around(lambda x: 0.3 < x < 1.7, 1.0, 0.0, 10.0, [0.3, 1.7])
    assert 0.3 < lo <= 0.3 + 1e-11 and 1.7 - 1e-11 <= hi < 1.7
    hole = interval_around(lambda x: x != 2.5, 1.0, 0.0, 10.0, [2.5])
    assert hole[0] == 0.0 and 2.5 - 1e-11 <= hole[1] < 2.5
    assert interval_around(lambda x: x > 5, 1.0, 0.0, 10.0, [5.0]) is None
    assert interval_around(lambda x: True, 1.0, 0.0, 10.0, []) == (0.0, 10.0)


def test_box_radius_of_known_regions():
    """The box radius is the largest box inside the region: a box region gives its half-width, a disk of radius
    R gives R / sqrt(2) (the box's corners touch the disk), within the bisection tolerance, never above."""
    from synth.certify.margins import box_radius

    r = box_radius(lambda x: float(np.max(np.abs(x))) < 0.37, 2, 1.0, 1e-9)
    assert 0.37 - 1e-8 <= r < 0.37
    r = box_radius(lambda x: float(np.linalg.norm(x)) < 0.5, 2, 1.0, 1e-9)
    assert r < 0.5 / math.sqrt(2) and r == pytest.approx(0.5 / math.sqrt(2), abs=1e-8)
    r = box_radius(lambda x: abs(float(x[0])) < 0.2, 1, 1.0, 1e-9)
    assert 0.2 - 1e-8 <= r < 0.2
    assert box_radius(lambda x: True, 2, 0.8, 1e-9) == 0.8
    # a failing patch off every ray (3-per-dimension grid: the axes and the diagonals) is still found by the
    # final grid check (sampled: a patch smaller than the check grid's spacing could be missed, docs/margins.md)
    r = box_radius(lambda x: not (0.25 < x[0] < 0.45 and 0.05 < x[1] < 0.15), 2, 1.0, 1e-9, grid=3)
    assert r < 0.45
