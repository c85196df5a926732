"""First-principles tests of the C-edge of two basic contacts: section (eq. 4) and tangent (Prop. 7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from synth import IllPosedError, Problem, c_edge_section, c_edge_tangent, contact_geometry
from synth.model.problem import ContactSpec

from ..strategies import SETTINGS, Scenario, box_problem, cross2, exact_gap, outward, rot, scenarios, solve_xy, unit

PAIRS = [("A", "A"), ("A", "B"), ("B", "B")]
TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
LEFT_WALL = [[-1.0, -1.0], [0.8, -1.0], [0.8, 1.0], [-1.0, 1.0]]  # edge 1 is x = 0.8, normal (1, 0)
RIGHT_WALL = [[1.8, -1.0], [3.0, -1.0], [3.0, 1.0], [1.8, 1.0]]  # edge 3 is x = 1.8, normal (-1, 0)


def two_contacts(pair: tuple[str, str]) -> st.SearchStrategy[Scenario]:
    """Random scenario with two contacts of the given types."""
    return scenarios(kinds=pair, n_contacts=2)


def well_conditioned(sc: Scenario) -> None:
    """Reject near-parallel contact normals (the section at fixed phi is then ill-conditioned)."""
    gi, gj = (contact_geometry(sc.problem, s) for s in sc.specs)
    assume(abs(cross2(gi.n, gj.n)) > 0.2)


def ruling_line(problem: Problem, spec: ContactSpec, phi: float) -> tuple[np.ndarray, float]:
    """``(N, d)`` with ``N . (x, y) = d`` on the C-face at ``phi``, from the raw polygons (not face_line)."""
    mob, fix = problem.mobile.vertices, problem.fixed[spec.fixed].vertices
    if spec.type == "B":
        a, b = fix[spec.fixed_index], fix[(spec.fixed_index + 1) % len(fix)]
        N = outward(a, b)  # the moved vertex (x, y) + R v must lie on the line N . (w - a) = 0
        return N, float(N @ (a - rot(phi) @ mob[spec.mobile_index]))
    u0, u1 = rot(phi) @ mob[spec.mobile_index], rot(phi) @ mob[(spec.mobile_index + 1) % len(mob)]
    N = outward(u0, u1)  # the fixed vertex m must lie on the moved edge line N . (m - (x, y) - R u0) = 0
    return N, float(N @ (fix[spec.fixed_index] - u0))


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS)
@settings(**SETTINGS)
@given(st.data(), st.floats(-0.5, 0.5))
def test_section_matches_independent_two_by_two_solve(pair: tuple[str, str], data: st.DataObject, dphi: float) -> None:
    """c_edge_section (eq. 4) at any phi is the solution of the two ruling-line equations, for A-A, A-B and B-B."""
    sc = data.draw(two_contacts(pair))
    well_conditioned(sc)
    phi = sc.problem.start.phi + dphi
    lines = [ruling_line(sc.problem, s, phi) for s in sc.specs]
    A = np.vstack([N for N, _ in lines])
    assume(abs(np.linalg.det(A)) > 0.2)
    xy = np.linalg.solve(A, [d for _, d in lines])
    sec = c_edge_section(sc.problem, *sc.pair, phi)
    assert sec.kind == "point"
    assert sec.point is not None
    np.testing.assert_allclose(sec.point, [xy[0], xy[1], sc.problem.rho * phi], atol=1e-9)
    for s in sc.specs:
        assert abs(exact_gap(sc.problem, s, sec.point)) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS)
@settings(**SETTINGS)
@given(st.data())
def test_section_at_start_is_the_start(pair: tuple[str, str], data: st.DataObject) -> None:
    """At the start orientation, the section of L_ij is the start configuration (both contacts hold there)."""
    sc = data.draw(two_contacts(pair))
    well_conditioned(sc)
    sec = c_edge_section(sc.problem, *sc.pair, sc.problem.start.phi)
    assert sec.point is not None
    np.testing.assert_allclose(sec.point, sc.p, atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS)
@settings(**SETTINGS)
@given(st.data())
def test_tangent_is_tangent_to_traced_intersection_curve(pair: tuple[str, str], data: st.DataObject) -> None:
    """c_edge_tangent is parallel to the finite-difference direction of the C-edge traced by Newton at phi +- h."""
    sc = data.draw(two_contacts(pair))
    well_conditioned(sc)
    gi, gj = (contact_geometry(sc.problem, s) for s in sc.specs)
    toward = sc.problem.p2 - sc.problem.p1
    raw = unit(np.cross(gi.n_prime, gj.n_prime))
    assume(abs(float(raw @ toward)) > 1e-3 * np.linalg.norm(toward))
    t = c_edge_tangent(gi, gj, toward)
    h = 1e-5
    plus, minus = (solve_xy(sc.problem, *sc.pair, sc.p[2] + s * h, sc.p) for s in (+1, -1))
    d = unit(plus - minus)
    assert float(np.linalg.norm(np.cross(d, t))) < 1e-7
    assert float(t @ toward) > 0
    assert float(np.linalg.norm(t)) == pytest.approx(1.0)


@pytest.mark.slow
@settings(**SETTINGS)
@given(two_contacts(("B", "B")))
def test_two_type_b_tangent_matches_paper_eqs_15_17(sc: Scenario) -> None:
    """For two type-B contacts the tangent is parallel to (t_x, t_y, rho) of eqs. 15-17 written with h, gamma, psi."""
    well_conditioned(sc)
    gi, gj = (contact_geometry(sc.problem, s) for s in sc.specs)
    phi, rho = sc.problem.start.phi, sc.problem.rho
    psi, dD = [], []
    for s in sc.specs:
        v = sc.problem.mobile.vertices[s.mobile_index]
        fix = sc.problem.fixed[s.fixed].vertices
        n = outward(fix[s.fixed_index], fix[(s.fixed_index + 1) % len(fix)])
        h_k, gamma_k, psi_k = math.hypot(*v), math.atan2(v[1], v[0]), math.atan2(n[1], n[0])
        psi.append(psi_k)
        dD.append(h_k * math.sin(psi_k + math.pi - gamma_k - phi))
    den = math.sin(psi[1] - psi[0])
    tx = (dD[0] * math.sin(psi[1]) - dD[1] * math.sin(psi[0])) / den
    ty = -(dD[0] * math.cos(psi[1]) - dD[1] * math.cos(psi[0])) / den
    paper = unit(np.array([tx, ty, rho]))
    t = c_edge_tangent(gi, gj, paper)
    np.testing.assert_allclose(t, paper, atol=1e-9)


def _box_on_table(goal_x: float = 1.0) -> Problem:
    return box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
                                 {"type": "B", "mobile_vertex": 1, "fixed": 0, "fixed_edge": 2}],
                       (0.0, 0.25, 0.0), (goal_x, 0.25, 0.0))


def _between_walls(second_vertex: int) -> Problem:
    return box_problem([LEFT_WALL, RIGHT_WALL],
                       [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 1},
                        {"type": "B", "mobile_vertex": second_vertex, "fixed": 1, "fixed_edge": 3}],
                       (1.3, 0.0, 0.0), (1.3, 0.5, 0.0))


@pytest.mark.parametrize("which", ["table", "walls"])
def test_parallel_and_antiparallel_cases_slide_along_a_line(which: str) -> None:
    """Parallel (box on table), antiparallel (walls, D_i = -D_j) normals: line section, pure sliding, gaps stay 0."""
    p = _box_on_table() if which == "table" else _between_walls(2)
    gi, gj = (contact_geometry(p, s) for s in p.contacts)
    toward = p.p2 - p.p1
    t = c_edge_tangent(gi, gj, toward)
    expected = np.array([1.0, 0.0, 0.0]) if which == "table" else np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(t, expected, atol=1e-15)
    np.testing.assert_allclose(abs(float(t @ gi.t_s)), 1.0, atol=1e-15)  # pure sliding
    sec = c_edge_section(p, p.contacts[0], p.contacts[1], 0.0)
    assert sec.kind == "line"
    assert sec.point is not None and sec.direction is not None
    assert float(np.linalg.norm(np.cross(sec.direction, t))) < 1e-15
    if which == "walls":
        assert gi.D == pytest.approx(-gj.D) and gi.D != pytest.approx(0.0)
    for s in np.linspace(-0.3, 0.7, 11):
        for spec in p.contacts:
            assert abs(exact_gap(p, spec, p.p1 + s * t)) < 1e-15
            assert abs(exact_gap(p, spec, sec.point + s * sec.direction)) < 1e-15
    # off phi = 0 the parallel ruling lines are distinct
    assert c_edge_section(p, p.contacts[0], p.contacts[1], 0.05).kind == "empty"


def test_box_on_table_rotation_breaks_one_corner() -> None:
    """For the box on the table, any small rotation lifts one corner and pushes the other into the table."""
    p = _box_on_table()
    for a in (1e-3, -1e-3):
        gaps = [exact_gap(p, s, p.p1 + np.array([0.0, 0.0, p.rho * a])) for s in p.contacts]
        assert max(gaps) > 0 and min(gaps) < 0  # a rotation lifts one corner and sinks the other


def test_walls_with_corners_at_same_height_are_degenerate() -> None:
    """Corners at the same height between parallel walls: n'_i = -n'_j, the C-faces are tangent, IllPosedError."""
    p = _between_walls(1)
    gi, gj = (contact_geometry(p, s) for s in p.contacts)
    np.testing.assert_allclose(gi.n_prime, -gj.n_prime, atol=1e-15)
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        c_edge_tangent(gi, gj, p.p2 - p.p1)


def test_same_contact_twice_is_degenerate() -> None:
    """The same basic contact given twice has identical normals: IllPosedError."""
    p = _box_on_table()
    g = contact_geometry(p, p.contacts[0])
    with pytest.raises(IllPosedError, match="parallel"):
        c_edge_tangent(g, g, np.array([1.0, 0.0, 0.0]))


def test_goal_orthogonal_to_tangent_raises() -> None:
    """A goal direction orthogonal to the C-edge tangent gives no sense of motion: IllPosedError."""
    p = _box_on_table()
    gi, gj = (contact_geometry(p, s) for s in p.contacts)
    with pytest.raises(IllPosedError, match="orthogonal"):
        c_edge_tangent(gi, gj, np.array([0.0, 1.0, 0.3]))


@pytest.mark.slow
@pytest.mark.parametrize("pair", PAIRS)
@settings(**SETTINGS)
@given(st.data())
def test_tangent_sense_follows_toward(pair: tuple[str, str], data: st.DataObject) -> None:
    """Reversing `toward` reverses the tangent: the sense is the one with t . (p2 - p1) > 0."""
    sc = data.draw(two_contacts(pair))
    gi, gj = (contact_geometry(sc.problem, s) for s in sc.specs)
    raw = np.cross(gi.n_prime, gj.n_prime)
    assume(float(np.linalg.norm(raw)) > 1e-3)
    w = unit(raw) + np.array([0.1, -0.2, 0.05])
    t = c_edge_tangent(gi, gj, w)
    np.testing.assert_allclose(c_edge_tangent(gi, gj, -w), -t, atol=1e-15)
    assert float(t @ w) > 0
    for g in (gi, gj):
        assert abs(float(t @ g.n_prime)) < 1e-12
