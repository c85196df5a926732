"""Margins checked against the forward model at their documented limits: the normal margin's search range, the
position margin's tolerance relative to a small search range, the final random check of the certified scale
whatever its seed, and margins that do not depend on how the command's three numbers are held."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from synth.certify import margins as mg
from synth.certify.scenarios import Scenario

from .test_certified_scale import _any_state, _cube, _exact_margin, _holds, _Plants, _sticking, plants  # noqa: F401

Region = Callable[[float, np.ndarray], bool]


def test_the_normal_margin_is_the_search_range_when_larger_rotations_hold_too() -> None:
    """With mu = 2 and the reaction along the normal, the reaction stays inside the rotated cone well beyond 45 degrees
    (the forward model is guaranteed for every rotation up to 1 rad), yet the margin is searched in [-pi/4, pi/4]
    only (docs/margins.md): it is pi/4 exactly, never more."""
    pr, st, v_c = _sticking(2.0, 0.0)
    modes = ("stick",)
    assert _exact_margin(lambda t: _holds(st, v_c, modes, Scenario(None, (t,), (0.0,))), 1.0, 400) == 1.0
    m = mg.margins_from_state(st, v_c, modes, size=pr.size)
    assert m.holds and m.normal_angle == math.pi / 4


@pytest.mark.parametrize("size", [0.15, 0.2])
def test_the_position_margin_is_the_first_failure_to_1e_7_of_a_small_search_range(size: float) -> None:
    """A sticking pivot near its cone edge (reserve 0.002) whose contact point may move about 0.143 along the table:
    with a search range (size) of 0.15 or 0.2 the margin holds at both ends, lies within 1e-7 x size below the
    forward model's first failure, and the promise fails within 1e-7 x size beyond it."""
    pr, st, v_c = _sticking(0.3, 0.149)
    modes = ("stick",)

    def ok(d: float) -> bool:
        return _holds(st, v_c, modes, Scenario(None, (0.0,), (d,)))

    pos = _exact_margin(ok, size)
    assert 0.1 < pos < size
    r = mg.margins_from_state(st, v_c, modes, size=size).position
    assert pos - 1e-7 * size <= r <= pos
    assert ok(r) and ok(-r)
    assert not (ok(r + 1e-7 * size) and ok(-r - 1e-7 * size))


@pytest.mark.parametrize("dims", [1, 2])
def test_the_final_check_certifies_below_every_failing_plant_it_finds_whatever_the_seed(
        plants: Callable[[Region], _Plants], dims: int) -> None:  # noqa: F811 (the imported fixture)
    """A thin failing shell 2.7 < s < 2.74, between the rays' scan points (multiples of 0.625), is hit by a random
    plant now and then: for every seed the scale is at most SCALE_MAX and below every failing plant asked, and when
    one failed it is 0.999 times the smallest such scale (the set of that scale holds exactly)."""
    hit = 0
    for seed in range(12):
        pl = plants(lambda s, p: not 2.7 < s < 2.74)
        s, lim = mg.certified_scale(_any_state(), np.zeros(3), ("want",), _cube(dims), seed=seed)
        fails = pl.failures()
        assert s <= mg.SCALE_MAX
        if not fails:
            assert (s, lim) == (mg.SCALE_MAX, None)
            continue
        hit += 1
        first = min(c.s for c in fails)
        assert 2.7 < first < 2.74 and s < first
        assert s == pytest.approx(0.999 * first, rel=1e-12)
        assert lim is not None and lim["scale"] == first
    assert hit >= 3  # the shell is seen often enough for the check to matter


@pytest.mark.parametrize("hold", [list, tuple, lambda v: np.array([float(x) for x in v], dtype=object),
                                  lambda v: np.array([repr(float(x)) for x in v])],
                         ids=["list", "tuple", "object array", "string array"])
def test_margins_do_not_depend_on_how_the_commands_numbers_are_held(hold: Callable[[np.ndarray], object]) -> None:
    """The command's three numbers as a list, a tuple, an object array or an array of their decimal strings give
    exactly the margins of the float64 array (the command is read as floats)."""
    _pr, st, v_c = _sticking(1.0, 0.15)
    modes = ("stick",)
    want = mg.margins_from_state(st, v_c, modes)
    assert mg.margins_from_state(st, hold(v_c), modes) == want  # type: ignore[arg-type]
