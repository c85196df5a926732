"""The cheap guards of the per-step contact geometry: a contact naming a polygon, vertex or edge one past the last
is refused (not an IndexError), a non-problem is named, and tolerances of any real type are accepted."""

from __future__ import annotations

import numpy as np
import pytest

from synth import InputError
from synth.geometry.contact import contact_geometry
from synth.model.problem import ContactSpec

from ..strategies import box_problem

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _problem():
    return box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}],
                       (0.0, 0.25, 0.0), (1.0, 0.25, 0.0))


@pytest.mark.parametrize(("mobile", "fixed", "edge", "name"), [(0, 1, 2, "fixed"), (4, 0, 2, "mobile_index"),
                                                               (0, 0, 4, "fixed_index")])
def test_contact_one_past_the_last_feature_is_refused(mobile, fixed, edge, name):
    """A spec whose fixed polygon, mobile vertex or fixed edge is one past the last is an InputError naming it."""
    pr = _problem()
    with pytest.raises(InputError, match=name):
        contact_geometry(pr, ContactSpec("B", mobile, fixed, edge, 0.3))


def test_non_problem_is_named_by_its_type():
    """Something that is not a Problem is refused with its type in the message."""
    with pytest.raises(InputError, match="got str"):
        contact_geometry("box.toml", _problem().contacts[0])


@pytest.mark.parametrize("tol", [0, 1e-3, np.float64(1e-3), 0.0])
def test_inside_edge_accepts_any_non_negative_real_tolerance(tol):
    """inside_edge takes 0 (int), numpy floats and plain floats; the corner at 0.55 of its edge is inside."""
    g = contact_geometry(_problem(), _problem().contacts[0])
    assert 0.0 < g.edge_param < 1.0
    assert bool(g.inside_edge(tol))
