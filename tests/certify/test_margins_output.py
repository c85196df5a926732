"""The margins' JSON form and the sampled friction interval of more than two contacts, on inputs whose answer is
known exactly."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from synth.certify.margins import MU_MAX, Margins, mu_interval
from synth.geometry.state import ContactState
from tests.forward.states import random_state


def _margins(**over: object) -> Margins:
    base: dict[str, object] = dict(
        holds=True, exists=True, unique=True, min_normal_force=1.5, sliding_speed_margin=math.inf,
        stick_friction_margin=0.25, mu_interval=(0.1, 0.7), mu_interval_exists=(0.0, math.nan), normal_angle=0.03,
        position=0.002, certified_scale=0.5,
        certified_set={"mu": [0.2, 0.4], "normal_angle": 0.01, "position": 0.001, "default": True},
        limiting={"normal_angle": [0.005, -math.inf], "outcome": "ambiguous"}, modes=("slide+", "stick"),
        methods={"mu_interval": "exact", "normal_angle": "sampled"})
    base.update(over)
    return Margins(**base)  # type: ignore[arg-type]


def test_json_form_names_angles_in_radians_everywhere_and_keeps_every_other_field() -> None:
    """normal_angle becomes normal_angle_rad at the top level and in certified_set, limiting and computed (the
    renamed methods); every other field keeps its name and value; the modes are a list; the order of the keys is
    the dataclass's (with the renamed ones in place)."""
    m = _margins()
    d = m.to_dict()
    assert "normal_angle" not in d and d["normal_angle_rad"] == 0.03
    assert d["certified_set"] == {"mu": [0.2, 0.4], "normal_angle_rad": 0.01, "position": 0.001, "default": True}
    assert d["limiting"] == {"normal_angle_rad": [0.005, None], "outcome": "ambiguous"}
    assert d["computed"] == {"mu_interval": "exact", "normal_angle_rad": "sampled"} and "methods" not in d
    assert d["modes"] == ["slide+", "stick"]
    assert list(d)[:7] == ["holds", "exists", "unique", "min_normal_force", "sliding_speed_margin",
                           "stick_friction_margin", "mu_interval"]
    assert list(d).index("normal_angle_rad") == 8
    for k in ("holds", "exists", "unique", "min_normal_force", "stick_friction_margin", "position",
              "certified_scale"):
        assert d[k] == getattr(m, k)
    assert d["mu_interval"] == [0.1, 0.7]
    json.dumps(d, allow_nan=False)  # strict JSON: no NaN or Infinity left


def test_json_form_turns_every_non_finite_number_into_null_at_any_depth() -> None:
    """Infinities (no sliding contact) and NaN (no desired solution) become None, in tuples, lists and nested
    dicts; finite numbers, strings, booleans and None are unchanged; a limiting of None stays None."""
    m = _margins(min_normal_force=math.nan, mu_interval=(math.nan, math.nan), limiting=None,
                 certified_set={"mu": [-math.inf, 0.4], "deep": {"x": [math.nan, 1.0, "a"]}, "default": False})
    d = m.to_dict()
    assert d["sliding_speed_margin"] is None and d["min_normal_force"] is None
    assert d["mu_interval"] == [None, None] and d["mu_interval_exists"] == [0.0, None]
    assert d["certified_set"] == {"mu": [None, 0.4], "deep": {"x": [None, 1.0, "a"]}, "default": False}
    assert d["limiting"] is None
    json.dumps(d, allow_nan=False)


def _with_contacts(state: ContactState, k: int) -> ContactState:
    return ContactState(state.contacts[:k], state.damping, state.pose, state.rho)


@pytest.mark.parametrize("threshold", [0.7, 2.5, 9.999])
def test_friction_interval_of_three_contacts_is_sampled_and_brackets_a_known_threshold(threshold: float) -> None:
    """With three contacts the interval is sampled (exact is False); for a predicate that holds exactly for
    mu < threshold it is [0, threshold] to the bisection's 1e-12 relative (the scan's points at MU_MAX / 2000 steps
    bracket it); for two contacts the same predicate is found by the exact breakpoints' pieces (exact is True)."""
    rng = np.random.default_rng(7)
    st = random_state(rng, 3)
    v_c = np.array([0.3, -1.0, 0.2])
    (lo, hi), exact = mu_interval(st, v_c, lambda s: s.contacts[0].mu < threshold, 0.1)
    assert exact is False
    assert lo == 0.0 and threshold - 2e-11 <= hi < threshold
    (lo, hi), exact = mu_interval(st, v_c, lambda s: s.contacts[0].mu > threshold, MU_MAX)
    assert exact is False and hi == MU_MAX and threshold < lo <= threshold + 2e-11
    (lo, hi), exact = mu_interval(_with_contacts(st, 2), v_c, lambda s: True, 0.1)
    assert exact is True and (lo, hi) == (0.0, MU_MAX)


def test_friction_interval_of_three_contacts_finds_a_gap_narrower_than_the_scan_step() -> None:
    """A predicate failing only on (1.0, 1.004), narrower than the scan's step MU_MAX / 2000 = 0.005 and between two
    of its points (1.0 and 1.005, where it holds): the middle of that piece finds it, so the interval around 0.5 ends
    at 1.0 and the one around 2.0 starts at 1.004 (to 1e-12 relative); inside the gap there is no interval."""
    st = random_state(np.random.default_rng(8), 3)
    v_c = np.array([0.1, -1.0, 0.0])

    def pred(s: ContactState) -> bool:
        mu = s.contacts[0].mu
        return not 1.0 < mu < 1.004

    (lo, hi), _ = mu_interval(st, v_c, pred, 0.5)
    assert lo == 0.0 and hi == pytest.approx(1.0, abs=2e-11)
    (lo, hi), _ = mu_interval(st, v_c, pred, 2.0)
    assert lo == pytest.approx(1.004, abs=2e-11) and hi == MU_MAX
    (lo, hi), _ = mu_interval(st, v_c, pred, 1.002)
    assert math.isnan(lo) and math.isnan(hi)
