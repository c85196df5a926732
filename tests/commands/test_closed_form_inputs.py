"""The closed form's inputs reach the physics: the pose, the named contacts, beta, the goal tolerance, the printed
eq. 12 and the prediction switch (each checked against an independent computation of what it changes)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from synth import IllPosedError, make_problem
from synth.commands.closed_form import closed_form_command, closed_form_from_state
from synth.forward import predict
from synth.geometry import vec3
from synth.geometry.desired import desired_velocity
from synth.geometry.state import contact_state
from synth.model.problem import Pose

from ..strategies import box_problem, rot

BOX = [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
WALL = [[2.0, -1.0], [3.0, -1.0], [3.0, 3.0], [2.0, 3.0]]
CORNERS = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
           {"type": "B", "mobile_vertex": 1, "fixed": 0, "fixed_edge": 2}]


def _box_on_table(goal_x: float = 1.0, **command) -> object:
    """The 1 x 0.5 box on both bottom corners on the table, its goal ``goal_x`` along it."""
    data = {"mu": 0.3, "mobile": {"vertices": BOX}, "fixed": [{"vertices": TABLE}], "contacts": CORNERS,
            "start": {"x": 0.0, "y": 0.25, "phi": 0.0}, "goal": {"x": goal_x, "y": 0.25, "phi": 0.0}}
    if command:
        data["command"] = command
    return make_problem(data)


def _corner(goal: tuple[float, float, float], phi: float = 0.3, mu: float = 0.3):
    """The box standing on its corner 0 on the table, tilted by ``phi``."""
    v0 = rot(phi) @ np.array([-0.5, -0.25])
    return box_problem([TABLE], CORNERS[:1], (float(-v0[0]), float(-v0[1]), phi), goal, mu=mu)


def test_command_from_a_pose_past_the_goal_slides_back():
    """At a pose past the goal (x = 2 on the table, goal at x = 1) the desired motion is back along -x, and the
    forward model moves the box at it: the command is computed at the given pose, not at the start."""
    pr = _box_on_table()
    cmd = closed_form_command(pr, pose=Pose(2.0, 0.25, 0.0))
    assert np.allclose(cmd.v_t, [-pr.command.speed, 0.0, 0.0], atol=1e-14)
    assert cmd.desired_modes == ("slide-", "slide-")
    (sol,) = cmd.predicted.solutions
    assert np.allclose(sol.v_o, cmd.v_t, atol=1e-12)


def test_command_for_one_named_contact_of_two_pushes_on_that_contact_only():
    """Naming only corner 0 of a box resting on two: the closed form is Prop. 6's (one mode, one cone edge)
    and its v_f is -push times that contact's cone edge unit(n' - mu v_f), computed by hand."""
    pr = _box_on_table(speed=1.0, push=0.5)
    cmd = closed_form_command(pr, contacts=(pr.contacts[0],))
    assert len(cmd.desired_modes) == 1 and cmd.details["edges"] == ["e_minus"]
    rho = pr.rho
    n1 = np.array([0.0, 1.0, -0.5 / rho])  # n_q = n_x r_y - n_y r_x = -(0 - -0.5) = -0.5
    f = np.array([1.0, 0.0, 0.25 / rho])   # v_q = n_x r_x + n_y r_y = 0.25
    e = n1 - 0.3 * f
    assert np.allclose(cmd.v_f, -0.5 * e / np.linalg.norm(e), atol=1e-14)


def test_beta_of_the_problem_weights_the_two_cone_edges():
    """With beta = (1, 3) from the problem's [command], v_f = -push unit(e_0 + 3 e_1) (Prop. 8), by hand."""
    pr = _box_on_table(speed=1.0, push=0.5, beta=[1.0, 3.0])
    cmd = closed_form_command(pr)
    rho = pr.rho
    f = np.array([1.0, 0.0, 0.25 / rho])
    e0 = np.array([0.0, 1.0, -0.5 / rho]) - 0.3 * f
    e1 = np.array([0.0, 1.0, 0.5 / rho]) - 0.3 * f
    w = e0 / np.linalg.norm(e0) + 3.0 * e1 / np.linalg.norm(e1)
    assert np.allclose(cmd.v_f, -0.5 * w / np.linalg.norm(w), atol=1e-14)


def test_goal_within_the_problem_tolerance_is_already_reached():
    """A goal 0.1 tol from the start (tol = 1e-6 size) is the start: ill-posed, however far above 1e-12."""
    tol = _box_on_table().tol
    pr = _box_on_table(goal_x=0.1 * tol)
    with pytest.raises(IllPosedError, match="already at the goal"):
        closed_form_command(pr)
    st = contact_state(pr)
    with pytest.raises(IllPosedError, match="already at the goal"):
        closed_form_from_state(st, pr.p2, 1.0, 0.5, tol=tol)
    assert closed_form_from_state(st, pr.p2, 1.0, 0.5, tol=1e-12).v_t[0] == pytest.approx(1.0)


def test_three_contacts_are_refused_with_the_count():
    """The closed form is defined for one or two contacts: three (two corners and a wall) are refused, naming three."""
    data = {"mu": 0.3, "mobile": {"vertices": BOX}, "fixed": [{"vertices": TABLE}, {"vertices": WALL}],
            "contacts": [*CORNERS, {"type": "B", "mobile_vertex": 1, "fixed": 1, "fixed_edge": 3}],
            "start": {"x": 1.5, "y": 0.25, "phi": 0.0}, "goal": {"x": 1.0, "y": 0.25, "phi": 0.0}}
    pr = make_problem(data)
    with pytest.raises(IllPosedError, match="needs one or two contacts, this situation has 3"):
        closed_form_command(pr)


def test_paper_literal_uses_the_printed_eq_12_for_the_desired_motion():
    """With ``paper_literal`` the desired motion rotates about the reference point (printed eq. 12), which differs
    from the corrected one for a goal that turns the object; the default is the corrected formula."""
    pr = _corner((1.0, 0.8, 0.7))
    st = contact_state(pr)
    lit = desired_velocity(st.contacts, pr.p1, pr.p2, 1.0, paper_literal=True)
    fixed = desired_velocity(st.contacts, pr.p1, pr.p2, 1.0)
    assert np.linalg.norm(lit - fixed) > 1e-3
    assert np.allclose(closed_form_from_state(st, pr.p2, 1.0, 0.5, paper_literal=True).v_t, lit, atol=1e-14)
    default = closed_form_from_state(st, pr.p2, 1.0, 0.5)
    assert np.allclose(default.v_t, fixed, atol=1e-14)
    assert default.method == "closed-form"


def test_prediction_is_attached_by_default_and_only_then():
    """The forward-model outcome is attached unless ``predict=False``; the attached one is predict(state, v_c)."""
    pr = _box_on_table()
    st = contact_state(pr)
    cmd = closed_form_from_state(st, pr.p2, 1.0, 0.5)
    assert cmd.predicted is not None
    assert cmd.predicted.status == predict(st, cmd.v_c).status == "unique"
    assert closed_form_from_state(st, pr.p2, 1.0, 0.5, predict=False).predicted is None
    assert closed_form_command(pr, predict=False).predicted is None


def _corner_flat():
    """The box on its corner 0 at phi = 0 with rho = 1: n = (0, 1), r = (0.5, 0.25), n_q = -0.5, v_q = 0.25."""
    return box_problem([TABLE], CORNERS[:1], (0.0, 0.25, 0.0), (1.0, 0.25, 0.0), rho=1.0)


@pytest.mark.parametrize(("goal_x", "sense"), [(1.0, -1), (-1.0, +1)])
def test_paper_literal_cone_edge_is_built_from_the_unit_normal(goal_x, sense):
    """The printed rule: sliding along +t_p (toward +x here) pushes against e_minus, the other way against e_plus,
    each edge being unit(n_hat + sense mu v_f) with the *unit* normal n_hat = n' / |n'| (by hand)."""
    pr = _corner_flat()
    st = contact_state(pr)
    cmd = closed_form_from_state(st, np.array([goal_x, 0.25, 0.0]), 0.1, 0.5, paper_literal=True, predict=False)
    assert cmd.details["edges"] == ["e_minus" if sense < 0 else "e_plus"]
    n_hat = np.array([0.0, 1.0, -0.5]) / np.sqrt(1.25)
    e = n_hat + sense * 0.3 * np.array([1.0, 0.0, 0.25])
    assert np.allclose(cmd.v_f, -0.5 * e / np.linalg.norm(e), atol=1e-14)
    assert cmd.method == "paper-literal"


def test_paper_literal_tie_goes_to_e_plus():
    """A goal reached by the printed eq. 12's pure rotation has v_t . t_p = 0 exactly: the printed rule's
    "otherwise" branch, e_plus."""
    pr = _corner_flat()
    st = contact_state(pr)
    g = st.contacts[0].scalars
    q2 = 0.75
    ax = math.cos(q2) * g.rx - math.sin(q2) * g.ry  # p1 + R(alpha_r) r, the printed p_aux (p1 = (0, 0.25, 0))
    cmd = closed_form_from_state(st, np.array([ax, 0.25, q2]), 1.0, 0.5, paper_literal=True, predict=False)
    assert vec3.dot(tuple(cmd.v_t), vec3.cross(g.n_prime, g.t_r)) == 0.0
    assert cmd.details["edges"] == ["e_plus"]


def _far_square(mu: float):
    """A 0.1 square far from the reference point (rho = 0.2) on the table: n' = (0, 1, -15), v_f = (1, 0, 15), so the
    edge e_plus = unit(n' + mu v_f) of a slide toward -x has n'.e = (226 - 225 mu) / |n' + mu v_f|."""
    sq = [[-3.0, -3.0], [-2.9, -3.0], [-2.9, -2.9], [-3.0, -2.9]]
    pr = make_problem({"mu": 3.0, "rho": 0.2, "mobile": {"vertices": sq}, "fixed": [{"vertices": TABLE}],
                       "start": {"x": 3.0, "y": 3.0, "phi": 0.0}, "goal": {"x": 2.0, "y": 3.0, "phi": 0.0},
                       "contacts": CORNERS[:1]})
    st = contact_state(pr)
    return pr, replace(st, contacts=tuple(replace(g, mu=mu) for g in st.contacts))


@pytest.mark.parametrize(("k", "refused"), [(0.1, True), (10.0, False)])
def test_cone_edge_pressing_below_the_press_tolerance_of_its_normal_is_refused(k, refused):
    """An edge with 0 < n'.e <= PRESS_TOL |n'| (1e-12 |n'|, |n'| = 15 here) does not press the contact: refused, naming
    the edge; one with n'.e ten times that is accepted. mu is set so that n'.e = k PRESS_TOL |n'| (by hand)."""
    n, f = np.array([0.0, 1.0, -15.0]), np.array([1.0, 0.0, 15.0])
    mu0 = 226.0 / 225.0
    target = k * 1e-12 * np.linalg.norm(n)
    mu = mu0 - target * np.linalg.norm(n + mu0 * f) / 225.0
    e = n + mu * f
    assert float(n @ e) / np.linalg.norm(e) == pytest.approx(target, rel=0.01)
    pr, st = _far_square(mu)
    assert np.allclose(st.contacts[0].n_prime, n) and np.allclose(st.contacts[0].v_f, f)
    if refused:
        with pytest.raises(IllPosedError, match=r"edge e_plus has n'\.e = "):
            closed_form_from_state(st, pr.p2, 1.0, 0.5, predict=False)
    else:
        assert closed_form_from_state(st, pr.p2, 1.0, 0.5, predict=False).details["edges"] == ["e_plus"]


def test_only_the_ratio_of_the_beta_weights_matters():
    """Weights (0.1, 0.1) and (0.3, 0.9) command the same v_f as (1, 1) and (1, 3): Prop. 8 normalizes the weighted
    sum of the cone edges, however short it is."""
    pr = _box_on_table()
    st = contact_state(pr)
    for small, big in (((0.1, 0.1), (1.0, 1.0)), ((0.3, 0.9), (1.0, 3.0))):
        a = closed_form_from_state(st, pr.p2, 1.0, 0.5, small, predict=False)
        b = closed_form_from_state(st, pr.p2, 1.0, 0.5, big, predict=False)
        assert np.allclose(a.v_f, b.v_f, atol=1e-15)
        assert np.linalg.norm(a.v_f) == pytest.approx(0.5, rel=1e-14)
