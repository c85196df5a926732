"""The desired modes: a contact sticks exactly when its material point's sliding speed is below the tolerance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from synth.geometry.contact import contact_geometry
from synth.geometry.desired import STICK_REL_TOL, desired_modes, mode_of_slip, sliding_sense

from ..strategies import SETTINGS, Scenario, fd_velocity, material_point, scenarios, unit


def _slip_along_t(sc: Scenario, v: np.ndarray) -> float:
    """Sliding speed of the contact's material point along the physical tangent, by finite differences."""
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    w = material_point(sc.problem, g.c, sc.p)
    return float(fd_velocity(w, sc.p, v) @ g.t)


@settings(**SETTINGS)
@given(scenarios(n_contacts=1))
def test_stick_tolerance_separates_stick_from_slide_on_both_sides(sc: Scenario) -> None:
    """A motion whose relative sliding speed is half the stick tolerance sticks; twice it slides in its sense.

    The motion is the pure rotation about the contact point plus ``k`` times the unit sliding direction:
    its sliding speed is ``k |v_f|`` (checked here against finite differences of the rigid motion).
    """
    (spec,) = sc.specs
    g = contact_geometry(sc.problem, spec)
    t_r, v_f = unit(g.t_r), g.v_f
    assert abs(_slip_along_t(sc, t_r)) <= 1e-6  # the rotation about the contact point does not slide
    for k, want in ((0.5, "stick"), (-0.5, "stick"), (2.0, "slide+"), (-2.0, "slide-")):
        v = t_r + k * STICK_REL_TOL * unit(v_f)
        assert desired_modes((g,), v) == (want,), (k, want)
        assert desired_modes((g,), tuple(float(x) for x in v)) == (want,)
    big = t_r + 0.3 * unit(v_f)
    assert np.sign(_slip_along_t(sc, big)) == sliding_sense(desired_modes((g,), big)[0]) == 1


def test_stick_tolerance_is_relative_to_both_speeds():
    """The threshold scales with ``|v_t| |v_f|``: slips of 0.5 and 2 times ``tol |v_t| |v_f|`` fall on its two
    sides whatever the two norms."""
    for vt, vf in ((1.0, 1.0), (1e3, 2.0), (1e-4, 7.0), (3.0, 1e-5)):
        at = STICK_REL_TOL * vt * vf
        assert mode_of_slip(0.0, vt, vf) == "stick"
        assert mode_of_slip(0.5 * at, vt, vf) == mode_of_slip(-0.5 * at, vt, vf) == "stick"
        assert mode_of_slip(at, vt, vf) == "stick"  # the threshold itself sticks
        assert mode_of_slip(2 * at, vt, vf) == "slide+"
        assert mode_of_slip(-2 * at, vt, vf) == "slide-"


def test_sliding_sense_of_each_mode():
    """slide+ slides along +t (+1), slide- along -t (-1), stick not at all (0); other names are refused."""
    assert (sliding_sense("slide+"), sliding_sense("slide-"), sliding_sense("stick")) == (1, -1, 0)
    with pytest.raises(KeyError):
        sliding_sense("slide")
