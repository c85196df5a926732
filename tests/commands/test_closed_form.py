"""The closed-form command (Props. 5-8), checked against exact rigid motions and the forward model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings

from synth import IllPosedError, make_problem
from synth.commands.closed_form import closed_form_command, closed_form_from_state
from synth.forward import predict
from synth.geometry.desired import desired_velocity
from synth.geometry.state import contact_state

from ..strategies import SETTINGS, box_problem, fd_velocity, material_point, rot, scenarios

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def corner_on_table(goal: tuple[float, float, float], mu: float = 0.3, phi: float = 0.3):
    """A 1 x 0.5 box standing on its corner 0 on the table, tilted by ``phi``."""
    v0 = rot(phi) @ np.array([-0.5, -0.25])
    start = (float(-v0[0]), float(-v0[1]), phi)
    return box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}], start, goal, mu=mu)


def test_pivot_goal_gives_pure_rotation_about_contact_point():
    """A goal reached by rotating rigidly about the contact point gives v_t along t_r (eq. 12 erratum)."""
    pr0 = corner_on_table((0.0, 2.0, 0.0))
    g = contact_state(pr0).contacts[0]
    alpha = 0.2
    p2xy = g.c + rot(alpha) @ g.r
    pr = corner_on_table((float(p2xy[0]), float(p2xy[1]), pr0.start.phi + alpha))
    st = contact_state(pr)
    v_t = desired_velocity(st.contacts, pr.p1, pr.p2, 1.0)
    t_r = st.contacts[0].t_r
    assert np.allclose(v_t, t_r / np.linalg.norm(t_r), atol=1e-12)
    literal = desired_velocity(st.contacts, pr.p1, pr.p2, 1.0, paper_literal=True)
    assert np.linalg.norm(literal - v_t) > 0.05, "the printed eq. 12 rotates about the reference point"


def test_slide_goal_gives_pure_sliding():
    """A goal reached by translating along the table gives v_t along t_s."""
    pr0 = corner_on_table((0.0, 2.0, 0.0))
    s = pr0.start
    pr = corner_on_table((s.x + 0.7, s.y, s.phi))
    st = contact_state(pr)
    v_t = desired_velocity(st.contacts, pr.p1, pr.p2, 2.0)
    assert np.allclose(v_t, 2.0 * st.contacts[0].t_s, atol=1e-12)


def _assert_modes_are_the_sliding_senses(pr, st, cmd):
    """Each desired mode is the sense of the contact point's sliding under v_t, from the rigid motion itself
    (finite differences of the material point's track along the physical tangent t = (n_y, -n_x))."""
    p = pr.p1
    for g, mode in zip(st.contacts, cmd.desired_modes, strict=True):
        slip = float(fd_velocity(material_point(pr, g.c, p), p, cmd.v_t) @ g.t)
        scale = float(np.linalg.norm(cmd.v_t) * np.linalg.norm(g.v_f))
        if mode == "stick":
            assert abs(slip) <= 1e-6 * scale, (mode, slip)
        else:
            assert (slip > 0) == (mode == "slide+") or abs(slip) <= 1e-6 * scale, (mode, slip)


@settings(**SETTINGS)
@given(scenarios(n_contacts=1))
def test_one_contact_command_moves_forward_model_at_v_t(sc):
    """With B = b I the corrected closed form makes the forward model move exactly at v_t (one contact)."""
    pr = sc.problem
    st = contact_state(pr)
    try:
        cmd = closed_form_command(pr)
    except IllPosedError:
        assume(False)
        raise
    g = st.contacts[0]
    assert abs(g.n_prime @ cmd.v_t) <= 1e-9 * np.linalg.norm(g.n_prime)
    assert math.isclose(float(np.linalg.norm(cmd.v_t)), pr.command.speed, rel_tol=1e-12)
    assert math.isclose(float(np.linalg.norm(cmd.v_f)), pr.command.push, rel_tol=1e-12)
    wanted = [s for s in cmd.predicted.solutions if np.allclose(s.v_o, cmd.v_t, atol=1e-9)]
    assert cmd.desired_modes[0] == "stick" or wanted, cmd.predicted
    _assert_modes_are_the_sliding_senses(pr, st, cmd)
    if cmd.desired_modes[0] != "stick":
        # the solution moving at v_t is the one in the desired modes, and it is the only outcome
        assert all(tuple(s.modes) == cmd.desired_modes for s in wanted), cmd.predicted
        assert cmd.predicted.status == "unique" and len(cmd.predicted.solutions) == 1, cmd.predicted


@pytest.mark.slow
@settings(**SETTINGS)
@given(scenarios(n_contacts=2, mu=0.2))
def test_two_contact_command_moves_forward_model_along_c_edge(sc):
    """With B = b I the two-contact closed form moves the forward model along the C-edge at v_t."""
    pr = sc.problem
    try:
        cmd = closed_form_command(pr)
    except IllPosedError:
        assume(False)
        raise
    st = contact_state(pr)
    for g in st.contacts:
        assert abs(g.n_prime @ cmd.v_t) <= 1e-9 * np.linalg.norm(g.n_prime)
    assume(all(m != "stick" for m in cmd.desired_modes))
    _assert_modes_are_the_sliding_senses(pr, st, cmd)
    sols = [s for s in cmd.predicted.solutions if tuple(s.modes) == cmd.desired_modes]
    # The intended sliding solution always exists: with B = b I the contact forces that hold v_o = v_t are
    # lam_k = b push beta_k / (|d_k| |beta_i e_i + beta_j e_j|) > 0 along the chosen cone edges d_k.
    assert sols, cmd.predicted
    assert np.allclose(sols[0].v_o, cmd.v_t, atol=1e-8)
    assert all(lam > 0 for lam in sols[0].lam_n), sols[0]


def test_printed_cone_changes_the_motion_when_n_q_nonzero():
    """The printed cone (from n_hat) leaves the forward model off v_t when n_q != 0; the corrected one does not."""
    pr0 = corner_on_table((0.0, 2.0, 0.0), mu=0.6)
    s = pr0.start
    pr = corner_on_table((s.x + 0.7, s.y, s.phi), mu=0.6)
    st = contact_state(pr)
    assert abs(st.contacts[0].n_q) > 0.1
    good = closed_form_command(pr)
    lit = closed_form_command(pr, paper_literal=True)
    (sg,) = good.predicted.solutions
    assert np.allclose(sg.v_o, good.v_t, atol=1e-12)
    v_lit = [np.asarray(x.v_o) for x in lit.predicted.solutions]
    assert all(np.linalg.norm(v - lit.v_t) > 1e-3 for v in v_lit)


def test_box_on_table_matches_hand_computation():
    """Box sliding on a table (two type-B contacts): v_t = speed * x and v_f = -push unit(e0- + e1-)."""
    pr = make_problem({
        "mu": 0.3, "mobile": {"vertices": [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]},
        "fixed": [{"vertices": TABLE}], "start": {"x": 0, "y": 0.25, "phi": 0}, "goal": {"x": 1, "y": 0.25, "phi": 0},
        "rho": 0.5, "command": {"speed": 2.0, "push": 0.5}})
    cmd = closed_form_command(pr)
    assert np.allclose(cmd.v_t, [2.0, 0, 0])
    # by hand: n' = (0, 1, -/+ 0.5/0.5), v_f = (1, 0, 0.25/0.5)
    e0 = np.array([0, 1, -1.0]) - 0.3 * np.array([1, 0, 0.5])
    e1 = np.array([0, 1, 1.0]) - 0.3 * np.array([1, 0, 0.5])
    w = e0 / np.linalg.norm(e0) + e1 / np.linalg.norm(e1)
    assert np.allclose(cmd.v_f, -0.5 * w / np.linalg.norm(w), atol=1e-14)


def test_start_at_goal_is_ill_posed():
    """A start already at the goal raises IllPosedError naming the reason."""
    pr = corner_on_table((0.0, 2.0, 0.0))
    s = pr.start
    pr = corner_on_table((s.x, s.y, s.phi))
    with pytest.raises(IllPosedError, match="already at the goal"):
        closed_form_command(pr)


def test_cone_edge_with_nonpositive_n_dot_e_is_ill_posed():
    """A chosen cone edge with n'.e <= 0 raises IllPosedError."""
    # A small square far from the reference point, diagonally: n_q v_q / rho^2 is large, so with
    # mu = 3 the edge e_plus (sliding toward -x) has n'.e_plus = 226 - 225 mu < 0.
    sq = [[-3.0, -3.0], [-2.9, -3.0], [-2.9, -2.9], [-3.0, -2.9]]
    pr = make_problem({
        "mu": 3.0, "rho": 0.2, "mobile": {"vertices": sq}, "fixed": [{"vertices": TABLE}],
        "start": {"x": 3.0, "y": 3.0, "phi": 0.0}, "goal": {"x": 2.0, "y": 3.0, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})
    g = contact_state(pr).contacts[0]
    assert g.ne_plus <= 0 < g.ne_minus
    with pytest.raises(IllPosedError, match="n'.e"):
        closed_form_command(pr)


def test_degenerate_c_edge_is_ill_posed():
    """Two contacts with parallel C-face normals raise IllPosedError (degenerate C-edge)."""
    pr = make_problem({
        "mu": 0.3, "mobile": {"vertices": [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]},
        "fixed": [{"vertices": TABLE}], "start": {"x": 0, "y": 0.25, "phi": 0}, "goal": {"x": 1, "y": 0.25, "phi": 0}})
    st = contact_state(pr)
    st2 = type(st)((st.contacts[0], st.contacts[0]), st.damping, st.pose, st.rho)
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        closed_form_from_state(st2, pr.p2, 1.0, 0.5)


def test_prediction_is_attached():
    """Every closed-form command carries its forward-model prediction."""
    pr = corner_on_table((1.0, 0.5, 0.3))
    cmd = closed_form_command(pr)
    assert cmd.predicted is not None and cmd.predicted.status in ("unique", "ambiguous", "none")
    assert predict(contact_state(pr), cmd.v_c).status == cmd.predicted.status
