"""The C-edge section at oblique normals (a fixed vertex on a turning mobile edge and a corner on the table), the
line direction and the coincidence tolerance at equality, and the argument each bad input is named by."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from synth import IllPosedError, InputError, c_edge_section, c_edge_tangent, contact_geometry
from synth.geometry.cedge import c_edge_direction

from ..strategies import box_problem, outward, rot

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
PEG = [[0.0, 0.1], [0.8, 0.3], [0.0, 0.5]]  # vertex 1 touches the box's left side x = 0.8
SPECS = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
         {"type": "A", "mobile_edge": 3, "fixed": 1, "fixed_vertex": 1}]


def _peg_and_table():
    return box_problem([TABLE, PEG], SPECS, (1.3, 0.25, 0.0), (2.0, 0.8, 0.0))


def _ruling(problem, spec, phi):
    """``(N, d)`` with ``N . (x, y) = d`` on the C-face at ``phi``, from the raw polygons."""
    mob, fix = problem.mobile.vertices, problem.fixed[spec.fixed].vertices
    if spec.type == "B":
        a, b = fix[spec.fixed_index], fix[(spec.fixed_index + 1) % len(fix)]
        N = outward(a, b)
        return N, float(N @ (a - rot(phi) @ mob[spec.mobile_index]))
    u0, u1 = rot(phi) @ mob[spec.mobile_index], rot(phi) @ mob[(spec.mobile_index + 1) % len(mob)]
    N = outward(u0, u1)
    return N, float(N @ (fix[spec.fixed_index] - u0))


@pytest.mark.parametrize("phi", [0.3, -0.2, 0.6])
def test_section_at_oblique_normals_is_on_both_ruling_lines(phi):
    """With the type-A normal turned by phi the two normals are oblique (|sin| < 1): the section still solves both
    ruling lines, with q = rho phi."""
    p = _peg_and_table()
    (Ni, di), (Nj, dj) = (_ruling(p, s, phi) for s in p.contacts)
    assert abs(Ni[0] * Nj[1] - Ni[1] * Nj[0]) < 0.99
    xy = np.linalg.solve(np.array([Ni, Nj]), np.array([di, dj]))
    sec = c_edge_section(p, p.contacts[0], p.contacts[1], phi)
    assert sec.kind == "point"
    np.testing.assert_allclose(sec.point, [xy[0], xy[1], p.rho * phi], atol=1e-13)


def _walls(right: float):
    """The box between walls x = 0.75 (normal +x) and x = ``right`` (normal -x), its corners 0 and 2 touching."""
    left = [[-1.0, -1.0], [0.75, -1.0], [0.75, 1.0], [-1.0, 1.0]]
    rwall = [[right, -1.0], [3.0, -1.0], [3.0, 1.0], [right, 1.0]]
    return box_problem([left, rwall], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 1},
                                       {"type": "B", "mobile_vertex": 2, "fixed": 1, "fixed_edge": 3}],
                       (1.25, 0.0, 0.0), (1.25, 0.5, 0.0))


def test_line_section_runs_along_the_contact_tangent():
    """Between two walls the C-edge is a line along the contacts' tangent t = (n_y, -n_x) = (0, -1), through the
    point D n on the first wall's ruling line."""
    p = _walls(1.75)
    sec = c_edge_section(p, p.contacts[0], p.contacts[1], 0.0)
    assert sec.kind == "line"
    np.testing.assert_array_equal(sec.direction, [0.0, -1.0, 0.0])
    np.testing.assert_allclose(sec.point, [1.25, 0.0, 0.0], atol=1e-15)


def _two_tables(drop: float):
    low = [[-5.0, -1.0 - drop], [5.0, -1.0 - drop], [5.0, -drop], [-5.0, -drop]]
    return box_problem([TABLE, low], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
                                      {"type": "B", "mobile_vertex": 1, "fixed": 1, "fixed_edge": 2}],
                       (0.0, 0.25, 0.0), (1.0, 0.25, 0.0))


@pytest.mark.parametrize("which", ["parallel", "antiparallel"])
def test_ruling_lines_exactly_tol_apart_coincide(which):
    """The coincidence test is inclusive: ruling lines exactly tol = 2^-20 apart (exact in binary) are one line."""
    d = 2.0 ** -20
    p = _two_tables(d) if which == "parallel" else _walls(1.75 + d)
    assert c_edge_section(p, p.contacts[0], p.contacts[1], 0.0, tol=d).kind == "line"
    assert c_edge_section(p, p.contacts[0], p.contacts[1], 0.0, tol=0.5 * d).kind == "empty"


def test_bad_arguments_are_named():
    """A non-contact, a non-finite angle or tolerance, a non-geometry or a bad tolerance is named in the error."""
    p = _peg_and_table()
    ci, cj = p.contacts
    with pytest.raises(InputError, match=r"\bci\b"):
        c_edge_section(p, "x", cj, 0.0)
    with pytest.raises(InputError, match=r"\bcj\b"):
        c_edge_section(p, ci, "x", 0.0)
    with pytest.raises(InputError, match=r"\bphi\b"):
        c_edge_section(p, ci, cj, float("nan"))
    with pytest.raises(InputError, match=r"\btol\b"):
        c_edge_section(p, ci, cj, 0.0, tol=float("inf"))
    with pytest.raises(InputError, match=r"\btol\b"):
        c_edge_section(p, ci, cj, 0.0, tol=-1.0)
    g = contact_geometry(p, ci)
    with pytest.raises(InputError, match=r"\bgi\b"):
        c_edge_tangent("x", g, np.ones(3))
    with pytest.raises(InputError, match=r"\bgj\b"):
        c_edge_tangent(g, "x", np.ones(3))
    with pytest.raises(InputError, match=r"\btoward\b"):
        c_edge_tangent(g, g, np.ones(2))
    with pytest.raises(InputError, match=r"\brel_tol\b"):
        c_edge_tangent(g, g, np.ones(3), rel_tol=2.0)


def test_degeneracy_bound_is_inclusive_and_reaches_the_tangent():
    """Normals whose cross product is exactly rel_tol |a| |b| (2^-30, exact in binary) are degenerate; the bound
    given to c_edge_tangent is the one applied (normals 1e-10 apart pass at 1e-11, not at the default 1e-9)."""
    a, b = (1.0, 0.0, 0.0), (1.0, 2.0 ** -30, 0.0)
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        c_edge_direction(a, b, (0.0, 0.0, 1.0), rel_tol=2.0 ** -30)
    assert c_edge_direction(a, b, (0.0, 0.0, 1.0), rel_tol=2.0 ** -31) == (0.0, 0.0, 1.0)
    p = _peg_and_table()
    g = contact_geometry(p, p.contacts[0])
    h = replace(g, n=np.array([math.sin(1e-10), math.cos(1e-10)]), r=np.array([0.5, 0.25]))
    g = replace(g, r=np.array([0.5, 0.25]))
    with pytest.raises(IllPosedError, match="degenerate C-edge"):
        c_edge_tangent(g, h, np.array([0.0, 0.0, 1.0]))
    t = c_edge_tangent(g, h, np.array([0.0, 0.0, 1.0]), rel_tol=1e-11)
    assert abs(float(t @ g.n_prime)) <= 1e-12 and abs(float(t @ h.n_prime)) <= 1e-12


def test_degenerate_c_edge_error_shows_the_normals_to_six_decimals():
    """The error names the parallel normals rounded to 6 decimals."""
    with pytest.raises(IllPosedError, match=r"n'_i = \[0\.123457, 1\.0, 0\.0\]"):
        c_edge_direction((0.1234567, 1.0, 0.0), (0.1234567, 1.0, 0.0), (0.0, 0.0, 1.0))
