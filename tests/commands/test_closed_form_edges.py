"""The closed form's choice of cone edge at its edges: the stick tolerance's scaling with |v_t| and |v_f| (and its
inclusive boundary), the refusal on both sides of the friction coefficient where the chosen edge stops pressing (the
corrected and the printed cone), the error's naming of the contact and its edge, the paper-literal path's desired
modes and ties, two cone edges that cancel, and the commanded twist as a rigid motion of the object."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from synth import IllPosedError, Problem, make_problem
from synth.commands.closed_form import _check_press, closed_form_command
from synth.commands.result import PRESS_TOL
from synth.geometry.desired import STICK_REL_TOL, mode_of_slip

from ..strategies import rot

Array = np.ndarray[Any, np.dtype[np.float64]]

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
WALL = [[-1.0, -5.0], [0.0, -5.0], [0.0, 5.0], [-1.0, 5.0]]  # edge 1 is the line x = 0, outward normal (1, 0)
TRI = [[-2.0, -2.0], [-1.0, -2.5], [-1.0, -1.5]]  # vertex 0 touches the wall, the reference point is (2, 2) from it
RHO = 0.5
TILTED = math.atan2(0.8, 0.6)  # the whole scene turned so that n = (0.6, 0.8): n_x, n_y both non-zero
#: |n'|^2 = 1 + 4^2 and n'.v_f = 4 * 4 for the wall scene (see _wall), in every orientation.
N2, NF = 17.0, 16.0


def _wall(theta: float, mu: float, goal: tuple[float, float, float], speed: float = 0.25) -> Problem:
    """Vertex 0 of a triangle against a wall, the whole scene turned by ``theta``: n = R(theta)(1, 0),
    r = R(theta)(2, 2), rho = 0.5, so n' = (n, n_q / rho) = (n, 4) and v_f = (t, v_q / rho) = (t, 4),
    t = R(theta)(0, -1). ``goal`` is (x, y, phi) in {W}."""
    r = rot(theta)
    start = r @ np.array([2.0, 2.0])
    return make_problem({
        "mu": mu, "rho": RHO, "mobile": {"vertices": TRI},
        "fixed": [{"vertices": [[float(c) for c in r @ np.array(v)] for v in WALL]}],
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 1}],
        "start": {"x": float(start[0]), "y": float(start[1]), "phi": theta},
        "goal": {"x": goal[0], "y": goal[1], "phi": goal[2]},
        "command": {"speed": speed, "push": 0.5}})


def _wall_vectors(theta: float) -> tuple[Array, Array, Array, Array]:
    """By hand for :func:`_wall`: n', v_f, t_r = (-r_y, r_x, rho) and the physical tangent t."""
    n = rot(theta) @ np.array([1.0, 0.0])
    t = np.array([n[1], -n[0]])
    r = rot(theta) @ np.array([2.0, 2.0])
    nq, vq = n[0] * r[1] - n[1] * r[0], n @ r
    return (np.array([n[0], n[1], nq / RHO]), np.array([t[0], t[1], vq / RHO]), np.array([-r[1], r[0], RHO]), t)


@pytest.mark.parametrize("theta", [0.0, TILTED])
@pytest.mark.parametrize("k", [0.5, -0.5, 2.0, -2.0])
def test_stick_tolerance_is_relative_to_the_speed_and_to_the_friction_vector(theta: float, k: float) -> None:
    """A goal reached by rotating about the contact point plus a slide alpha_s along t has the sliding speed
    v_f . v_t = k STICK_REL_TOL |v_t| |v_f| (|v_t| = 0.25, |v_f| = sqrt(17)): a stick (e_plus, a tie) for |k| = 0.5,
    slide+ (e_minus) for k = 2 and slide- (e_plus) for k = -2, by both the corrected and the printed rule."""
    npr, vf, tr, t = _wall_vectors(theta)
    alpha = 0.5  # rotation about the contact point [rad]
    c = np.zeros(2)  # the contact point (the wall's line through the origin)
    r = rot(theta) @ np.array([2.0, 2.0])
    # v_t is parallel to w = alpha t_r + alpha_s t_s and v_f . t_r = 0, v_f . t_s = 1: slip = |v_t| alpha_s / |w|
    alpha_s = k * STICK_REL_TOL * math.sqrt(N2) * alpha * float(np.linalg.norm(tr))
    goal = c + rot(alpha) @ r + alpha_s * t
    pr = _wall(theta, 0.3, (float(goal[0]), float(goal[1]), theta + alpha))
    cmd = closed_form_command(pr, predict=False)
    slip = float(vf @ cmd.v_t)
    assert np.linalg.norm(cmd.v_t) == pytest.approx(0.25, rel=1e-12)
    assert slip / (STICK_REL_TOL * 0.25 * np.linalg.norm(vf)) == pytest.approx(k, rel=1e-3)
    want = "stick" if abs(k) < 1 else ("slide+" if k > 0 else "slide-")
    assert cmd.desired_modes == (want,)
    assert cmd.details["edges"] == ["e_minus" if want == "slide+" else "e_plus"]
    assert cmd.details["ties"] == ([0] if want == "stick" else [])
    e = npr + (-1 if want == "slide+" else 1) * 0.3 * vf
    assert np.allclose(cmd.v_f, -0.5 * e / np.linalg.norm(e), atol=1e-14)


def _pivot_on_table(goal_x: float) -> Problem:
    """A triangle whose vertex 0 is the reference point, on the table at the origin (rho = 1, |v_t| = 1):
    n' = (0, 1, 0), v_f = (1, 0, 0), t_r = (0, 0, 1). Goal: a rotation by 0.5 rad about the vertex plus a slide
    ``goal_x``."""
    return make_problem({
        "mu": 0.3, "rho": 1.0, "mobile": {"vertices": [[0.0, 0.0], [1.0, 1.0], [-1.0, 1.0]]},
        "fixed": [{"vertices": TABLE}], "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}],
        "start": {"x": 0.0, "y": 0.0, "phi": 0.0}, "goal": {"x": goal_x, "y": 0.0, "phi": 0.5},
        "command": {"speed": 1.0, "push": 0.5}})


@pytest.mark.parametrize("paper_literal", [False, True])
def test_sliding_speed_exactly_at_the_stick_tolerance_is_a_stick(paper_literal: bool) -> None:
    """v_t = (2 x_goal, 0, 1) / |.| with x_goal = STICK_REL_TOL / 2 gives, in floats, v_f . v_t = STICK_REL_TOL
    |v_t| |v_f| exactly (|v_t| = |v_f| = 1): the tolerance is inclusive (mode_of_slip's "<="), a stick and a tie."""
    cmd = closed_form_command(_pivot_on_table(STICK_REL_TOL / 2), paper_literal=paper_literal, predict=False)
    vf = np.array([1.0, 0.0, 0.0])
    slip, vtn = float(vf @ cmd.v_t), float(np.linalg.norm(cmd.v_t))
    assert vtn == 1.0 and slip == STICK_REL_TOL * vtn * 1.0  # the construction: exactly at the boundary
    assert mode_of_slip(slip, vtn, 1.0) == "stick"
    assert cmd.desired_modes == ("stick",)
    # the tie goes to e_plus; the printed rule has no tie: e_minus as v_t . (n' x t_r) = v_t . (1, 0, 0) > 0
    assert cmd.details["ties"] == [0] and cmd.details["edges"] == ["e_minus" if paper_literal else "e_plus"]
    # twice as far along the table it slides toward +x, reacting along e_minus
    far = closed_form_command(_pivot_on_table(STICK_REL_TOL), paper_literal=paper_literal, predict=False)
    assert far.desired_modes == ("slide+",) and far.details["edges"] == ["e_minus"] and far.details["ties"] == []


@pytest.mark.parametrize("theta", [0.0, TILTED])
@pytest.mark.parametrize("paper_literal", [False, True])
@pytest.mark.parametrize("side", [0.99, 1.01])
def test_sliding_is_refused_exactly_above_the_friction_where_the_edge_stops_pressing(
        theta: float, paper_literal: bool, side: float) -> None:
    """Sliding down the wall (v_f . v_t > 0) pushes against e_minus = unit(m - mu v_f) with m = n' (corrected) or
    n' / |n'| (printed), so n'.e > 0 iff mu < mu* = n'.m / n'.v_f: 17/16 resp. sqrt(17)/16. At 0.99 mu* the command
    pushes along -e_minus; at 1.01 mu* it is refused, naming contact 0 and its edge e_minus."""
    npr, vf, _, _ = _wall_vectors(theta)
    m = npr / np.linalg.norm(npr) if paper_literal else npr
    mu_star = float(npr @ m) / NF
    assert float(npr @ vf) == pytest.approx(NF, rel=1e-14) and float(npr @ npr) == pytest.approx(N2, rel=1e-14)
    mu = side * mu_star
    goal = rot(theta) @ np.array([2.0, 1.0])  # one unit along t = R(theta)(0, -1)
    pr = _wall(theta, mu, (float(goal[0]), float(goal[1]), theta))
    e = m - mu * vf
    assert (float(npr @ e) > 0) == (side < 1)
    if side < 1:
        cmd = closed_form_command(pr, paper_literal=paper_literal, predict=False)
        assert cmd.desired_modes == ("slide+",) and cmd.details["edges"] == ["e_minus"]
        assert np.allclose(cmd.v_f, -0.5 * e / np.linalg.norm(e), atol=1e-14)
    else:
        with pytest.raises(IllPosedError, match=r"^contact 0: the chosen friction-cone edge e_minus has n'\.e = -"):
            closed_form_command(pr, paper_literal=paper_literal, predict=False)


@pytest.mark.parametrize("nn", [1.0, math.sqrt(N2), 1e6])
def test_an_edge_pressing_exactly_at_the_press_tolerance_is_refused(nn: float) -> None:
    """The documented refusal n'.e <= PRESS_TOL |n'| is inclusive (as check_presses of the QP): n'.e equal to the
    bound is refused, naming the contact and the edge; twice the bound is accepted."""
    with pytest.raises(IllPosedError, match=r"^contact 2: the chosen friction-cone edge e_minus has n'\.e"):
        _check_press(2, -1, PRESS_TOL * nn, nn)
    with pytest.raises(IllPosedError, match=r"^contact 0: the chosen friction-cone edge e_plus has n'\.e"):
        _check_press(0, 1, PRESS_TOL * nn, nn)
    _check_press(1, 1, 2 * PRESS_TOL * nn, nn)


@pytest.mark.parametrize("theta", [0.0, TILTED])
@pytest.mark.parametrize("paper_literal", [False, True])
@pytest.mark.parametrize("motion", ["down", "up", "printed-pivot"])
def test_desired_modes_and_ties_are_the_sign_of_the_sliding_speed(theta: float, paper_literal: bool,
                                                                   motion: str) -> None:
    """Each command's desired mode is the sign of v_f . v_t (v_f by hand; stick below STICK_REL_TOL |v_t| |v_f|),
    the tied contacts are exactly the sticking ones and only they, and the edge is e_minus iff slide+: sliding down
    or up the wall, and the printed eq. 12's pure rotation (p2 = p1 + R(alpha) r, stick in the printed rule, whose
    edge is then round-off: not checked)."""
    npr, vf, tr, _ = _wall_vectors(theta)
    p1 = rot(theta) @ np.array([2.0, 2.0])
    alpha = 0.5
    if motion == "printed-pivot":
        c, s = math.cos(alpha), math.sin(alpha)
        r = (float(p1[0]), float(p1[1]))  # r = p1 - c with c at the origin
        goal = (p1[0] + (c * r[0] - s * r[1]), p1[1] + (s * r[0] + c * r[1]), theta + alpha)
    else:
        g = rot(theta) @ np.array([2.0, 1.0 if motion == "down" else 6.0])  # printed: r . t = -2 shifts alpha_s by +2
        goal = (g[0], g[1], theta)
    pr = _wall(theta, 0.2, (float(goal[0]), float(goal[1]), float(goal[2])))  # below both mu*: presses
    cmd = closed_form_command(pr, paper_literal=paper_literal, predict=False)
    slip = float(vf @ cmd.v_t)
    bound = STICK_REL_TOL * float(np.linalg.norm(cmd.v_t)) * float(np.linalg.norm(vf))
    want = "stick" if abs(slip) <= bound else ("slide+" if slip > 0 else "slide-")
    if motion != "printed-pivot" or paper_literal:  # the construction: the intended motion
        assert want == {"down": "slide+", "up": "slide-", "printed-pivot": "stick"}[motion]
    assert cmd.desired_modes == (want,)
    assert cmd.details["ties"] == ([0] if want == "stick" else []) and cmd.details["tie"] == (want == "stick")
    if not (paper_literal and want == "stick"):
        assert cmd.details["edges"] == ["e_minus" if want == "slide+" else "e_plus"]
        assert np.sign(float(cmd.v_t @ np.cross(npr, tr))) == np.sign(slip)  # v_f . t_p > 0: the two rules agree


def _pinched(beta: tuple[float, float]) -> Problem:
    """Vertex 0 (the reference point) pinched between the frictionless table (n_a = (0, 1)) and a ceiling sloping up at
    3/4 (n_b = (0.6, -0.8), mu = 0.75); the goal turns the triangle about the vertex."""
    return make_problem({
        "mu": 0.75, "rho": 1.0, "mobile": {"vertices": [[0.0, 0.0], [2.0, 0.25], [2.0, 1.25]]},
        "fixed": [{"vertices": TABLE}, {"vertices": [[0.0, 0.0], [4.0, 3.0], [0.0, 3.0]]}],
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2, "mu": 0.0},
                     {"type": "B", "mobile_vertex": 0, "fixed": 1, "fixed_edge": 0}],
        "start": {"x": 0.0, "y": 0.0, "phi": 0.0}, "goal": {"x": 0.0, "y": 0.0, "phi": -0.1},
        "command": {"beta": list(beta), "push": 0.5}})


@pytest.mark.parametrize("paper_literal", [False, True])
def test_two_cone_edges_that_cancel_are_refused_and_weighted_apart_they_push(paper_literal: bool) -> None:
    """The C-edge is the pure rotation about the pinched vertex, so both contacts stick and push along e_plus:
    e_a = n'_a = (0, 1, 0) and e_b = unit((0.6, -0.8, 0) + 0.75 (-0.8, -0.6, 0)) = (0, -1, 0) (by hand), which cancel
    for beta = (1, 1): refused as such. With beta = (2, 1) the sum is e_a and v_f = -push e_a."""
    e_b = np.array([0.6, -0.8, 0.0]) + 0.75 * np.array([-0.8, -0.6, 0.0])
    assert np.allclose(e_b / np.linalg.norm(e_b), [0.0, -1.0, 0.0], atol=1e-15)
    with pytest.raises(IllPosedError, match=r"the weighted cone edges beta_i e_i \+ beta_j e_j cancel"):
        closed_form_command(_pinched((1.0, 1.0)), paper_literal=paper_literal, predict=False)
    cmd = closed_form_command(_pinched((2.0, 1.0)), paper_literal=paper_literal, predict=False)
    assert cmd.desired_modes == ("stick", "stick") and cmd.details["edges"] == ["e_plus", "e_plus"]
    assert np.allclose(cmd.v_f, [0.0, -0.5, 0.0], atol=1e-14)


def test_commanded_twist_is_the_rigid_motion_of_the_object() -> None:
    """closed_form_command knows rho and the pose: its world twist (v_x, v_y, omega) moves the contact vertex (by finite
    differences of x(t) + R(phi + omega t) v) with normal speed n'.v_c and sliding speed v_f.v_c (by hand), and its
    object twist is the world (v_x, v_y) seen in {T}: R(phi)^T (v_x, v_y)."""
    theta = TILTED
    goal = rot(theta) @ np.array([2.0, 1.0])
    pr = _wall(theta, 0.3, (float(goal[0]), float(goal[1]), theta + 0.2))
    cmd = closed_form_command(pr)
    npr, vf, _, t = _wall_vectors(theta)
    tw = cmd.twist("world")
    p0 = rot(theta) @ np.array([2.0, 2.0])
    v = np.array(TRI[0])
    h = 1e-6

    def vertex(s: float) -> Array:
        return p0 + s * tw[:2] + rot(theta + s * tw[2]) @ v

    vel = (vertex(h) - vertex(-h)) / (2 * h)
    n = np.array([npr[0], npr[1]])
    assert float(n @ vel) == pytest.approx(float(npr @ cmd.v_c), abs=1e-8)
    assert float(t @ vel) == pytest.approx(float(vf @ cmd.v_c), abs=1e-8)
    assert tw[2] == pytest.approx(cmd.v_c[2] / RHO, rel=1e-15)
    to = cmd.twist("object")
    assert np.allclose(to[:2], rot(theta).T @ tw[:2], atol=1e-15) and to[2] == tw[2]
    d = cmd.to_dict()
    assert np.allclose([d["twist_world"][k] for k in ("v_x", "v_y", "omega_rad_s")], tw, atol=0)
    assert np.allclose([d["twist_object"][k] for k in ("v_x", "v_y", "omega_rad_s")], to, atol=0)


@pytest.mark.parametrize("scale", [1e-30, 1e-13, 1.0, 1e13, 4e29])
def test_only_the_ratio_of_the_weights_decides_whether_the_cone_edges_cancel(scale: float) -> None:
    """The weights beta and c beta give the same command for every c > 0 (only their ratio counts): on the pinched
    vertex the edges cancel for equal weights at every scale, and beta = c (2, 1) pushes along e_a = (0, 1, 0)."""
    with pytest.raises(IllPosedError, match="cancel"):
        closed_form_command(_pinched((scale, scale)), predict=False)
    cmd = closed_form_command(_pinched((2.0 * scale, scale)), predict=False)
    assert np.allclose(cmd.v_f, [0.0, -0.5, 0.0], atol=1e-14)
