"""basic_contact (the geometry of one contact from raw polygons) on a hand-solved corner, its argument checks, and
cone edges for a given friction coefficient."""

from __future__ import annotations

import numpy as np
import pytest

from synth import InputError
from synth.geometry.contact import basic_contact, contact_geometry
from synth.model.problem import MU_MAX, Pose

from ..strategies import box_problem

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]
CORNER = [{"type": "B", "mobile_vertex": 1, "fixed": 0, "fixed_edge": 2}]


def _problem():
    return box_problem([TABLE], CORNER, (0.0, 0.25, 0.0), (1.0, 0.25, 0.0), rho=0.5)


def test_corner_on_the_table_by_hand():
    """Corner 1 of the box at (0.3, 0.25) on the table's top edge (edge 2, (5, 0) to (-5, 0)): n = (0, 1), on the
    ruling line y = D = 0.25 (gap 0), c = (0.8, 0), r = (-0.5, 0.25), at 0.42 of the edge (length 10)."""
    pr = _problem()
    g = basic_contact(pr.mobile, pr.fixed[0], "B", 1, 2, Pose(0.3, 0.25, 0.0), 0.5, 0.7)
    np.testing.assert_allclose(g.n, [0.0, 1.0], atol=1e-15)
    assert g.gap == pytest.approx(0.0, abs=1e-15) and g.D == pytest.approx(0.25, abs=1e-15)
    np.testing.assert_allclose(g.c, [0.8, 0.0], atol=1e-15)
    np.testing.assert_allclose(g.r, [-0.5, 0.25], atol=1e-15)
    assert g.edge_param == pytest.approx(0.42) and g.edge_length == pytest.approx(10.0)
    assert (g.type, g.rho, g.mu) == ("B", 0.5, 0.7)
    assert g.scalars.nq == pytest.approx(0.5) and g.scalars.vq == pytest.approx(0.25)
    h = contact_geometry(pr, pr.contacts[0], Pose(0.3, 0.25, 0.0))
    np.testing.assert_allclose(h.n_prime, g.n_prime, atol=1e-15)


@pytest.mark.parametrize("mu", [-0.1, MU_MAX * 1.01, float("nan")])
def test_friction_coefficient_out_of_range_is_named(mu):
    """The friction coefficient must lie in [0, MU_MAX]: a value outside is an InputError naming mu."""
    pr = _problem()
    with pytest.raises(InputError, match=r"\bmu\b"):
        basic_contact(pr.mobile, pr.fixed[0], "B", 1, 2, Pose(0.3, 0.25, 0.0), 0.5, mu)


@pytest.mark.parametrize("mu", [0.0, 0.5, MU_MAX])
def test_friction_coefficient_in_range_is_accepted(mu):
    """Friction coefficients 0, 0.5 and MU_MAX are valid."""
    pr = _problem()
    assert basic_contact(pr.mobile, pr.fixed[0], "B", 1, 2, Pose(0.3, 0.25, 0.0), 0.5, mu).mu == mu


def test_fixed_polygon_that_is_not_one_is_named():
    """A fixed argument that is not a Polygon is an InputError naming 'fixed'."""
    pr = _problem()
    with pytest.raises(InputError, match=r"\bfixed\b"):
        basic_contact(pr.mobile, TABLE, "B", 1, 2, Pose(0.3, 0.25, 0.0), 0.5, 0.3)


@pytest.mark.parametrize("mu", [0.0, 0.5, 2.0])
def test_cone_edge_for_a_given_friction_coefficient(mu):
    """cone_edge(sense, mu=...) is unit(n' + sense mu v_f) with that mu (here n' = (0, 1, 1), v_f = (1, 0, 0.5))."""
    pr = _problem()
    g = basic_contact(pr.mobile, pr.fixed[0], "B", 1, 2, Pose(0.3, 0.25, 0.0), 0.5, 0.3)
    for sense in (1, -1):
        e = np.array([0.0, 1.0, 1.0]) + sense * mu * np.array([1.0, 0.0, 0.5])
        np.testing.assert_allclose(g.cone_edge(sense, mu=mu), e / np.linalg.norm(e), atol=1e-15)
    with pytest.raises(InputError, match=r"\bmu\b"):
        g.cone_edge(1, mu=-0.5)
