"""The sampled margins (certified scale, boxes, first failures) on plants whose outcome boundary is known exactly, the
uncertainty set's unit-box coordinates, and every field of the margins of commands judged by the forward model.

A margin is a promise: it is never larger than the truth, and it is the truth to the documented resolution. The
mechanics of :func:`certified_scale` are checked with a stand-in forward model (``predict`` patched) whose plants are
guaranteed exactly inside a region given in closed form, on a unit cube whose plant at scale ``s`` and boundary point
``u`` is the point ``p = s u`` itself.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from synth import load_problem
from synth.certify import margins as mg
from synth.certify.breakpoints import mu_breakpoints
from synth.certify.scenarios import Scenario, perturb_state
from synth.commands.closed_form import closed_form_command
from synth.errors import IllPosedError, InputError
from synth.forward import predict
from synth.forward.results import Prediction, Solution
from synth.geometry.desired import desired_velocity
from synth.geometry.state import ContactState, contact_state
from synth.model.problem import Problem, Uncertainty
from tests.forward.states import box_state, random_state

from ..strategies import box_problem, rot

ROOT = Path(__file__).resolve().parents[2]

Array = np.ndarray[Any, np.dtype[np.float64]]
Region = Callable[[float, Array], bool]

# --------------------------------------------------------------------------------------------
# Halton points: radical inverses in the first prime bases
# --------------------------------------------------------------------------------------------


def _primes(n: int) -> list[int]:
    """The first ``n`` primes, by trial division."""
    out: list[int] = []
    k = 2
    while len(out) < n:
        if all(k % p for p in out):
            out.append(k)
        k += 1
    return out


def _radical_inverse(k: int, b: int) -> Fraction:
    """``k``'s base-``b`` digits mirrored about the radix point (van der Corput): ``k = sum d_i b^i`` gives
    ``sum d_i b^-(i+1)``."""
    x, scale = Fraction(0), Fraction(1, b)
    while k:
        k, d = divmod(k, b)
        x += d * scale
        scale /= b
    return x


def test_halton_starts_with_the_known_terms_in_bases_2_3_and_5() -> None:
    """Base 2: 1/2, 1/4, 3/4, 1/8, 5/8; base 3: 1/3, 2/3, 1/9, 4/9, 7/9; base 5: 1/5, 2/5, 3/5, 4/5, 1/25."""
    h = mg._halton(5, 3)
    assert h.shape == (5, 3)
    np.testing.assert_allclose(h[:, 0], [1 / 2, 1 / 4, 3 / 4, 1 / 8, 5 / 8], rtol=0, atol=1e-15)
    np.testing.assert_allclose(h[:, 1], [1 / 3, 2 / 3, 1 / 9, 4 / 9, 7 / 9], rtol=0, atol=1e-15)
    np.testing.assert_allclose(h[:, 2], [1 / 5, 2 / 5, 3 / 5, 4 / 5, 1 / 25], rtol=0, atol=1e-15)


def test_halton_column_j_is_the_radical_inverse_of_1_2_3_in_the_jth_prime() -> None:
    """Every term of every column (ten dimensions: bases 2 ... 29) is the radical inverse of its index 1, 2, ..., exact
    to rounding, and lies strictly inside (0, 1)."""
    n, dims = 70, 10
    h = mg._halton(n, dims)
    assert h.shape == (n, dims)
    want = np.array([[float(_radical_inverse(i + 1, b)) for b in _primes(dims)] for i in range(n)])
    np.testing.assert_allclose(h, want, rtol=0, atol=1e-15)
    assert np.all((h > 0.0) & (h < 1.0))


@pytest.mark.parametrize("j", range(10))
def test_the_first_b2_minus_1_halton_terms_in_base_b_fill_the_grid_of_step_1_over_b2(j: int) -> None:
    """Low discrepancy: the first b^2 - 1 terms in the prime base b are exactly the points k / b^2, k = 1 ... b^2 - 1
    (each cell of the b^2-grid gets one point)."""
    b = _primes(10)[j]
    col = np.sort(mg._halton(b * b - 1, j + 1)[:, j])
    np.testing.assert_allclose(col, np.arange(1, b * b) / (b * b), rtol=0, atol=1e-14)


# --------------------------------------------------------------------------------------------
# certified_scale with a stand-in forward model
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Cube(mg.UncertaintyBox):
    """A ``K``-dimensional unit cube whose plant at scale ``s`` and point ``u`` is ``p = s u``, carried by a
    :class:`Scenario` (``mu`` holds ``s``, ``theta`` holds ``p``)."""

    def scenario(self, s: float, u: Array) -> Scenario:
        return Scenario(float(s), tuple(float(s) * float(x) for x in u), ())


def _cube(dims: int) -> _Cube:
    return _Cube(0.0, None, 1.0, 0.0, dims)


def _solution(modes: tuple[str, ...]) -> Solution:
    z = np.zeros(1)
    return Solution(np.zeros(3), modes, z, z, np.zeros(3))


WANT = ("want",)
GOOD = Prediction("unique", (_solution(WANT),))
BAD = Prediction("ambiguous", (_solution(WANT), _solution(("other",))))


@dataclass
class _Call:
    s: float  # the scale the plant was asked at
    p: Array  # the plant, s u
    ok: bool


class _Plants:
    """The stand-in forward model: the plant ``p`` at scale ``s`` is guaranteed iff ``region(s, p)``; every
    evaluation is logged."""

    def __init__(self, region: Region) -> None:
        self.region = region
        self.calls: list[_Call] = []

    def predict(self, sc: Scenario, v_c: Any) -> Prediction:
        assert sc.mu is not None
        p = np.array(sc.theta, dtype=float)
        ok = bool(self.region(sc.mu, p))
        self.calls.append(_Call(sc.mu, p, ok))
        return GOOD if ok else BAD

    def failures(self) -> list[_Call]:
        return [c for c in self.calls if not c.ok]


_STATE: list[ContactState] = []


def _any_state() -> ContactState:
    """A contact state to pass along (the stand-in model ignores it)."""
    if not _STATE:
        _STATE.append(random_state(np.random.default_rng(0), 1))
    return _STATE[0]


@pytest.fixture
def plants(monkeypatch: pytest.MonkeyPatch) -> Callable[[Region], _Plants]:
    """Install a stand-in forward model for ``certified_scale`` (``perturb_state`` hands the scenario through)."""

    def install(region: Region) -> _Plants:
        pl = _Plants(region)
        monkeypatch.setattr(mg, "predict", pl.predict)
        monkeypatch.setattr(mg, "perturb_state", lambda state, sc: sc)
        return pl

    return install


def _scale(dims: int, **kw: Any) -> tuple[float, dict[str, Any] | None]:
    return mg.certified_scale(_any_state(), np.zeros(3), WANT, _cube(dims), **kw)


def _cone(d: tuple[float, ...], a: float, eps: float = 1e-6) -> Region:
    """Fails exactly on the plants within ``eps`` rad of the direction ``d`` beyond infinity norm ``a``."""
    dn = np.asarray(d, dtype=float) / float(np.linalg.norm(d))

    def region(s: float, p: Array) -> bool:
        n = float(np.linalg.norm(p))
        return not (n > 0 and float(p @ dn) > n * math.cos(eps) and float(np.max(np.abs(p))) > a)

    return region


def _halton_direction(k: int, dims: int) -> tuple[float, ...]:
    """The k-th (from 1) Halton point mapped to [-1, 1]^dims and pushed radially onto the cube's boundary."""
    x = np.array([2.0 * float(_radical_inverse(k, b)) - 1.0 for b in _primes(dims)])
    return tuple(float(v) for v in x / float(np.max(np.abs(x))))


RES = 1e-3 * mg.SCALE_MAX  # the bisection's resolution: 1e-3 of the search range
COARSE_RES = 1e-2 * mg.SCALE_MAX


@pytest.mark.parametrize("radius", [0.9, 3.1, 8.4])
def test_certified_scale_of_a_ball_is_its_inscribed_cube_never_above(plants: Callable[[Region], _Plants],
                                                                       radius: float) -> None:
    """Plants guaranteed inside the ball |p| < R: the largest cube s [-1, 1]^3 inside is s* = R / sqrt(3) (its
    vertices touch the sphere); the scale is within the resolution below s*, the limiting plant fails just outside."""
    pl = plants(lambda s, p: float(np.linalg.norm(p)) < radius)
    s, lim = _scale(3)
    exact = radius / math.sqrt(3)
    assert exact - RES <= s < exact
    assert lim is not None and lim["outcome"] == "ambiguous" and lim["modes"] == [["want"], ["other"]]
    assert s < lim["scale"] <= s + RES
    p = np.array(lim["normal_angle"])
    assert np.linalg.norm(p) >= radius and lim["mu"] == lim["scale"] and lim["position"] == []
    assert all(c.s > s for c in pl.failures())  # nothing inside the certified set failed
    # the bisection after the first failing scan point stops at the resolution: from the bracket of one step,
    # SCALE_MAX / 16, to RES takes ceil(log2(step / RES)) halvings along the same ray
    i0 = next(i for i, c in enumerate(pl.calls) if not c.ok)
    u0 = pl.calls[i0].p / pl.calls[i0].s
    along = itertools.takewhile(lambda c: np.allclose(c.p, c.s * u0, rtol=0, atol=1e-12), pl.calls[i0 + 1:])
    assert sum(1 for _ in along) == math.ceil(math.log2(mg.SCALE_MAX / 16 / RES))


CONES: dict[str, tuple[float, ...]] = {
    "vertex (-1, 1, 1)": (-1.0, 1.0, 1.0),
    "vertex (-1, -1, -1)": (-1.0, -1.0, -1.0),
    "vertex (1, 1, -1)": (1.0, 1.0, -1.0),
    "face centre +e1": (1.0, 0.0, 0.0),
    "face centre -e2": (0.0, -1.0, 0.0),
    "face centre +e3": (0.0, 0.0, 1.0),
}
FINE_ONLY: dict[str, tuple[float, ...]] = {
    "edge centre (-1, 1, 0)": (-1.0, 1.0, 0.0),
    "edge centre (0, 1, -1)": (0.0, 1.0, -1.0),
    "Halton point 1": _halton_direction(1, 3),
    "Halton point 37": _halton_direction(37, 3),
    "Halton point 64": _halton_direction(64, 3),
}
ALL_RAYS: dict[str, tuple[float, ...]] = CONES | FINE_ONLY


@pytest.mark.parametrize("a", [0.37, 2.3, 4.71])
@pytest.mark.parametrize("d", list(ALL_RAYS.values()), ids=list(ALL_RAYS))
def test_a_failure_along_one_documented_ray_sets_the_scale(plants: Callable[[Region], _Plants],
                                                           d: tuple[float, ...], a: float) -> None:
    """Plants failing only in a thin cone (1e-6 rad) about one ray of the documented sampling (vertices, face and
    edge centres, the 64 Halton points of the boundary) beyond infinity norm a: the scale is a to the resolution,
    never above, and the limiting plant lies in that cone (no random point can find so thin a cone)."""
    pl = plants(_cone(d, a))
    s, lim = _scale(3)
    assert a - RES <= s < a
    assert lim is not None and s < lim["scale"] <= s + RES
    assert not _cone(d, a)(lim["scale"], np.array(lim["normal_angle"]))
    assert all(c.s > s for c in pl.failures())


@pytest.mark.parametrize("a", [0.37, 2.3, 4.71])
@pytest.mark.parametrize("d", list(CONES.values()), ids=list(CONES))
def test_coarse_scale_finds_failures_on_vertex_and_face_rays_to_its_resolution(plants: Callable[[Region], _Plants],
                                                                               d: tuple[float, ...],
                                                                               a: float) -> None:
    """coarse=True keeps the rays through the vertices and face centres, bisected to 1e-2 of the range."""
    plants(_cone(d, a))
    s, lim = _scale(3, coarse=True)
    assert a - COARSE_RES <= s < a
    assert lim is not None and s < lim["scale"]


@pytest.mark.parametrize("d", list(FINE_ONLY.values()), ids=list(FINE_ONLY))
def test_coarse_scale_does_not_look_along_edge_or_halton_rays(plants: Callable[[Region], _Plants],
                                                              d: tuple[float, ...]) -> None:
    """coarse=True has no edge-centre or Halton rays and no final check: a thin cone about one of those rays is not
    seen (the scale is the cap), as documented."""
    pl = plants(_cone(d, 2.3))
    assert _scale(3, coarse=True) == (mg.SCALE_MAX, None)
    assert not pl.failures()


@pytest.mark.parametrize("a2", [0.2, 0.5, 0.61, 0.77])
def test_a_later_ray_lowers_the_scale_found_by_an_earlier_one(plants: Callable[[Region], _Plants],
                                                              a2: float) -> None:
    """Two thin cones: about the first vertex (-1, -1, -1) beyond 0.9 and about the face centre +e3 beyond a2 < 0.9:
    the scale is a2 (the smaller), to 1e-3 of the range left after the first ray (at most 1), never above."""
    first, later = _cone((-1.0, -1.0, -1.0), 0.9), _cone((0.0, 0.0, 1.0), a2)
    pl = plants(lambda s, p: first(s, p) and later(s, p))
    s, lim = _scale(3)
    assert a2 - 1e-3 <= s < a2
    assert lim is not None and s < lim["scale"] <= s + 1e-3 and not later(lim["scale"], np.array(lim["normal_angle"]))
    assert all(c.s > s for c in pl.failures())


def _shell(a: float, b: float) -> Region:
    """Fails exactly on the plants asked at a scale in (a, b)."""
    return lambda s, p: not a < s < b


@pytest.mark.parametrize("dims", [1, 2])
def test_the_final_check_refuses_a_scale_where_a_random_plant_fails(plants: Callable[[Region], _Plants],
                                                                    dims: int) -> None:
    """A failing shell 2.55 < s < 2.95 lies between the rays' 16 scan points (multiples of 0.625): the rays miss it,
    the 256 random plants of the set do not; the scale is then reduced below every failure found (to 0.999 times the
    smallest), and never rises above one."""
    pl = plants(_shell(2.55, 2.95))
    s, lim = _scale(dims)
    fails = pl.failures()
    assert fails and all(2.55 < c.s < 2.95 for c in fails)
    assert lim is not None and lim["scale"] == min(c.s for c in fails)
    assert 0.999 * 2.55 <= s < lim["scale"]
    assert s == pytest.approx(0.999 * lim["scale"], rel=1e-12)


def test_the_final_check_also_runs_below_scale_one(plants: Callable[[Region], _Plants]) -> None:
    """A thin cone about the first vertex caps the rays at 0.9; a failing shell 0.285 < s < 0.33, between the later
    rays' scan points (multiples of about 0.056), is found by the random plants: the scale drops below it."""
    vertex = _cone((-1.0,), 0.9)
    pl = plants(lambda s, p: vertex(s, p) and not 0.285 < s < 0.33)
    s, lim = _scale(1)
    assert lim is not None and 0.285 < lim["scale"] < 0.33
    assert 0.999 * 0.285 <= s < lim["scale"]
    assert all(c.s > s for c in pl.failures())


def test_coarse_scale_has_no_final_check(plants: Callable[[Region], _Plants]) -> None:
    """The coarse scan (multiples of 1.25) misses the shell 2.55 < s < 2.95 and, without the final check, so does
    the coarse scale: it is the cap, and no random plant is asked."""
    pl = plants(_shell(2.55, 2.95))
    assert _scale(1, coarse=True) == (mg.SCALE_MAX, None)
    assert {round(c.s / 1.25, 9) % 1 for c in pl.calls} == {0.0}


def test_the_random_check_is_reproducible_and_seeded_by_zero_by_default(plants: Callable[[Region], _Plants]) -> None:
    """The random plants come from the seed: the same call gives the same scale, the default is seed 0, and another
    seed checks other plants (so the result depends on it here)."""
    plants(_shell(2.55, 2.95))
    first = _scale(1)
    assert _scale(1) == first
    assert _scale(1, seed=0) == first
    assert _scale(1, seed=1)[0] != first[0]


def test_a_plant_failing_arbitrarily_close_to_the_nominal_gives_scale_zero(
        plants: Callable[[Region], _Plants]) -> None:
    """Only the nominal plant is guaranteed: every bisection closes on 0; the scale is 0 and the limiting plant is
    reported."""
    plants(lambda s, p: not np.any(p))
    s, lim = _scale(2)
    assert s == 0.0
    assert lim is not None and 0.0 < lim["scale"] <= RES and lim["outcome"] == "ambiguous"


def test_a_failing_nominal_plant_gives_scale_zero_and_is_the_limiting_plant(
        plants: Callable[[Region], _Plants]) -> None:
    """The nominal plant itself fails: scale 0, limiting plant the nominal one (scale 0, no perturbation), and
    nothing else is asked."""
    pl = plants(lambda s, p: False)
    s, lim = _scale(3)
    assert s == 0.0
    assert lim == {"scale": 0.0, "mu": 0.0, "normal_angle": [0.0, 0.0, 0.0], "position": [],
                   "outcome": "ambiguous", "modes": [["want"], ["other"]]}
    assert len(pl.calls) == 1


def test_a_set_without_uncertain_parameters_is_certified_at_the_cap(plants: Callable[[Region], _Plants]) -> None:
    """No uncertain parameter (D = 0): only the nominal plant exists; it holds, so the scale is SCALE_MAX."""
    pl = plants(lambda s, p: True)
    assert _scale(0) == (mg.SCALE_MAX, None)
    assert len(pl.calls) == 1


def test_a_set_guaranteed_up_to_the_cap_is_certified_at_the_cap(plants: Callable[[Region], _Plants]) -> None:
    """Plants guaranteed exactly on the set scaled by SCALE_MAX (|p|_inf <= 10): every ray and random plant is inside,
    so the scale is the cap and nothing failed (the final check looks inside the set only)."""
    pl = plants(lambda s, p: float(np.max(np.abs(p))) <= mg.SCALE_MAX)
    assert _scale(3) == (mg.SCALE_MAX, None)
    assert not pl.failures()


def _rays(calls: list[_Call], steps: int, top: float) -> Iterator[tuple[float, ...]]:
    """The directions of consecutive groups of ``steps`` evaluations at ``top j / steps``, checking each group."""
    assert len(calls) % steps == 0
    for g in range(0, len(calls), steps):
        group = calls[g:g + steps]
        u = group[-1].p / group[-1].s
        for j, c in enumerate(group, 1):
            assert c.s == pytest.approx(top * j / steps, rel=1e-15)
            np.testing.assert_allclose(c.p, c.s * u, rtol=0, atol=1e-14)
        yield tuple(float(x) for x in u)


def _documented_rays(dims: int, coarse: bool) -> list[tuple[float, ...]]:
    """The vertices, the face centres, and (fine) the edge centres and the 64 Halton points of the boundary."""
    rays = [tuple(p) for p in itertools.product((-1.0, 1.0), repeat=dims)]
    rays += [tuple(float(sg) if k == i else 0.0 for k in range(dims)) for i in range(dims) for sg in (-1, 1)]
    if not coarse:
        for i, j in itertools.combinations(range(dims), 2):
            for a, b in itertools.product((-1.0, 1.0), repeat=2):
                rays.append(tuple(a if k == i else b if k == j else 0.0 for k in range(dims)))
        rays += [_halton_direction(k, dims) for k in range(1, 65) if any(2 * _radical_inverse(k, b) != 1
                                                                           for b in _primes(dims))]
    return rays


def _same_rays(got: list[tuple[float, ...]], want: list[tuple[float, ...]]) -> None:
    assert len(got) == len(want)
    np.testing.assert_allclose(np.array(sorted(got)), np.array(sorted(want)), rtol=0, atol=1e-14)


@pytest.mark.parametrize("dims", [1, 3])
def test_the_scale_is_sampled_as_documented(plants: Callable[[Region], _Plants], dims: int) -> None:
    """With every plant guaranteed: the nominal plant, then each documented ray scanned in 16 equal steps up to
    SCALE_MAX (vertices, face and edge centres, 64 Halton points), then 256 distinct random plants of the set, each
    asked as a boundary direction at a scale inside the set."""
    pl = plants(lambda s, p: True)
    assert _scale(dims) == (mg.SCALE_MAX, None)
    calls = pl.calls
    assert calls[0].s == 0.0 and not np.any(calls[0].p)
    rays, final = calls[1:-256], calls[-256:]
    _same_rays(list(_rays(rays, 16, mg.SCALE_MAX)), _documented_rays(dims, coarse=False))
    pts = np.array([c.p for c in final])
    for c in final:
        assert 0.0 < c.s <= mg.SCALE_MAX
        assert float(np.max(np.abs(c.p))) == pytest.approx(c.s, rel=1e-12)
    assert len({tuple(p) for p in pts}) == 256
    assert np.all(pts.min(axis=0) < -0.5 * mg.SCALE_MAX) and np.all(pts.max(axis=0) > 0.5 * mg.SCALE_MAX)


@pytest.mark.parametrize("dims", [1, 3])
def test_the_coarse_scale_is_sampled_as_documented(plants: Callable[[Region], _Plants], dims: int) -> None:
    """coarse=True: the nominal plant, then the vertices and face centres scanned in 8 equal steps, nothing else."""
    pl = plants(lambda s, p: True)
    assert _scale(dims, coarse=True) == (mg.SCALE_MAX, None)
    _same_rays(list(_rays(pl.calls[1:], 8, mg.SCALE_MAX)), _documented_rays(dims, coarse=True))


def test_the_final_check_is_bounded_to_eight_rounds_of_256_plants(plants: Callable[[Region], _Plants]) -> None:
    """Plants guaranteed only at the rays' scan points (multiples of 0.625) and at the nominal: the rays see no
    failure, every random plant fails; the check gives up after at most 8 rounds of 256 plants, each round's scale
    below the previous round's failures."""
    pl = plants(lambda s, p: (s / 0.625) % 1.0 == 0.0)
    s, lim = _scale(1)
    fails = pl.failures()
    assert 0 < len(fails) <= 8 * 256
    assert lim is not None and s < lim["scale"] == min(c.s for c in fails)


# --------------------------------------------------------------------------------------------
# The uncertainty set in unit coordinates
# --------------------------------------------------------------------------------------------


def _expected_plant(unc: Uncertainty, mu0: float, K: int, s: float, u: Array) -> Scenario:
    """The plant at point ``u`` of the unit box of ``s`` times ``unc``, from :meth:`Uncertainty.scaled`: friction
    ``u = -1 -> lo_s``, ``0 -> mu0``, ``+1 -> hi_s`` (linear on each side, never negative), then per contact
    the normal rotation ``u theta_s`` (capped at the angle margin's search range pi/4) and the shift ``u delta_s``."""
    sc = unc.scaled(s, mu0)
    left = [float(x) for x in u]
    mu = None
    if unc.mu is not None and unc.mu[0] < unc.mu[1]:
        assert sc.mu is not None
        a = left.pop(0)
        mu = max(0.0, mu0 + a * (mu0 - sc.mu[0]) if a < 0 else mu0 + a * (sc.mu[1] - mu0))
    th = [0.0] * K
    if unc.normal_angle > 0:
        th = [min(math.pi / 4, max(-math.pi / 4, sc.normal_angle * left.pop(0))) for _ in range(K)]
    de = [0.0] * K
    if unc.position > 0:
        de = [sc.position * left.pop(0) for _ in range(K)]
    assert not left
    return Scenario(mu, tuple(th), tuple(de))


def _same_plant(got: Scenario, want: Scenario) -> None:
    assert (got.mu is None) == (want.mu is None)
    if want.mu is not None:
        assert got.mu == pytest.approx(want.mu, rel=1e-12, abs=1e-15)
    assert len(got.theta) == len(want.theta) and len(got.delta) == len(want.delta)
    np.testing.assert_allclose(got.theta, want.theta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got.delta, want.delta, rtol=1e-12, atol=1e-15)


UNCERTAINTIES = {
    "friction, normals and positions": (Uncertainty((0.1, 0.9), 0.05, 0.01), 5),
    "friction and positions": (Uncertainty((0.1, 0.9), 0.0, 0.01), 3),
    "friction and normals": (Uncertainty((0.1, 0.9), 0.05, 0.0), 3),
    "normals and positions (friction a point)": (Uncertainty((0.4, 0.4), 0.05, 0.01), 4),
    "positions only": (Uncertainty(None, 0.0, 0.01), 2),
    "wide normals": (Uncertainty(None, 0.5, 0.0), 2),
}


@pytest.mark.parametrize("s", [0.0, 0.5, 1.0, 1.7])
@pytest.mark.parametrize(("unc", "dims"), list(UNCERTAINTIES.values()), ids=list(UNCERTAINTIES))
def test_a_unit_box_point_is_the_plant_of_the_scaled_uncertainty_set(unc: Uncertainty, dims: int, s: float) -> None:
    """Two contacts, nominal mu0 = 0.4 off the interval's middle: the box has one coordinate for friction (unless its
    interval is a point), then one per contact for each non-zero bound; u = -1, 0, +1 and points between map to the
    ends, the nominal and the linear interpolation of s times the set (Uncertainty.scaled), friction at least 0,
    rotations at most pi/4."""
    box, default = mg.uncertainty_box(unc, 0.4, 2, 3.0)
    assert box.dims == dims and default is False
    rng = np.random.default_rng(3)
    pts = [np.full(dims, -1.0), np.zeros(dims), np.full(dims, 1.0), np.full(dims, 0.5), np.full(dims, -0.5),
           *rng.uniform(-1.0, 1.0, (6, dims))]
    pts += [np.array([(-1.0) ** k * 0.8 for k in range(dims)]), np.array([(-1.0) ** (k + 1) for k in range(dims)])]
    for u in pts:
        _same_plant(box.scenario(s, u), _expected_plant(unc, 0.4, 2, s, u))


def test_the_friction_coordinate_interpolates_each_side_of_the_nominal_separately() -> None:
    """mu0 = 0.4 in [0.1, 0.9]: u = -1, -0.5, 0, 0.5, 1 give mu = 0.1, 0.25, 0.4, 0.65, 0.9 at scale 1; at scale 2 the
    lower end 0.4 - 2 * 0.3 < 0 is clipped to 0 and the upper one is 1.4."""
    box, _ = mg.uncertainty_box(Uncertainty((0.1, 0.9)), 0.4, 1, 1.0)
    assert box.dims == 1
    got = [box.scenario(1.0, np.array([a])).mu for a in (-1.0, -0.5, 0.0, 0.5, 1.0)]
    assert got == pytest.approx([0.1, 0.25, 0.4, 0.65, 0.9], abs=1e-15)
    assert box.scenario(2.0, np.array([-1.0])).mu == 0.0
    assert box.scenario(2.0, np.array([1.0])).mu == pytest.approx(1.4, abs=1e-15)
    assert box.scenario(2.0, np.array([-0.25])).mu == pytest.approx(0.25, abs=1e-15)


def test_normal_rotations_are_capped_at_the_angle_search_range_on_both_sides() -> None:
    """Normals +-0.5 rad scaled by 2: u = +-1 would rotate by +-1 rad, beyond the angle margin's range pi/4: capped
    at +-pi/4; u = +-0.5 (+-0.5 rad) and u = 0.7 (0.7 rad) are inside and kept."""
    box, _ = mg.uncertainty_box(Uncertainty(None, 0.5), 0.3, 3, 1.0)
    sc = box.scenario(2.0, np.array([1.0, -1.0, 0.5]))
    assert sc.theta == (math.pi / 4, -math.pi / 4, 0.5) and sc.mu is None and sc.delta == (0.0, 0.0, 0.0)
    sc = box.scenario(1.0, np.array([-0.5, 0.7, -1.0]))
    assert sc.theta == pytest.approx((-0.25, 0.35, -0.5), abs=1e-15)


def test_unused_parameters_are_not_perturbed() -> None:
    """A set of positions only leaves friction at the nominal (None) and every normal unrotated (exact zeros); a set
    of normals only leaves every contact point in place."""
    pos, _ = mg.uncertainty_box(Uncertainty(None, 0.0, 0.02), 0.3, 2, 1.0)
    sc = pos.scenario(1.5, np.array([1.0, -0.5]))
    assert sc.mu is None and sc.theta == (0.0, 0.0) and sc.delta == pytest.approx((0.03, -0.015), abs=1e-15)
    ang, _ = mg.uncertainty_box(Uncertainty(None, 0.02, 0.0), 0.3, 2, 1.0)
    sc = ang.scenario(1.5, np.array([1.0, -0.5]))
    assert sc.mu is None and sc.delta == (0.0, 0.0) and sc.theta == pytest.approx((0.03, -0.015), abs=1e-15)


@pytest.mark.parametrize(("mu0", "lo", "hi"), [(0.3, 0.24, 0.36), (1.0, 0.8, 1.2), (0.11, 0.088, 0.132),
                                               (0.09, 0.07, 0.11), (0.05, 0.03, 0.07), (0.01, 0.0, 0.03),
                                               (0.0, 0.0, 0.02)])
def test_the_default_set_is_twenty_percent_of_friction_at_least_002_and_small_normal_and_position_errors(
        mu0: float, lo: float, hi: float) -> None:
    """DEFAULT_UNCERTAINTY: friction mu0 (1 -+ 0.2), at least +-0.02 (the threshold is mu0 = 0.1: both sides), never
    below 0; normals +-0.02 rad; contact points +-0.01 times the size; it says it is the default."""
    box, default = mg.uncertainty_box(None, mu0, 3, 2.5)
    assert default is True
    assert box.mu0 == mu0 and box.K == 3 and box.dims == 7
    assert box.mu is not None and box.mu == pytest.approx((lo, hi), abs=1e-15)
    assert box.normal_angle == 0.02 and box.position == pytest.approx(0.025, abs=1e-15)
    assert box.to_dict(default) == {"mu": pytest.approx([lo, hi], abs=1e-15), "normal_angle": 0.02,
                                    "position": pytest.approx(0.025, abs=1e-15), "default": True}


def test_a_given_set_is_kept_and_a_point_friction_interval_is_no_coordinate() -> None:
    """A problem's [uncertainty] is used as given (not the default); friction is a coordinate only when its
    interval has width: (0.2, 0.6) is kept, (0.4, 0.4) and None are not."""
    box, default = mg.uncertainty_box(Uncertainty((0.2, 0.6), 0.03, 0.004), 0.5, 2, 7.0)
    assert default is False
    assert (box.mu0, box.mu, box.normal_angle, box.position, box.K) == (0.5, (0.2, 0.6), 0.03, 0.004, 2)
    assert box.to_dict(False) == {"mu": [0.2, 0.6], "normal_angle": 0.03, "position": 0.004, "default": False}
    for mu in ((0.4, 0.4), None):
        box, _ = mg.uncertainty_box(Uncertainty(mu, 0.03, 0.0), 0.4, 2, 7.0)
        assert box.mu is None and box.dims == 2
        assert box.to_dict(False) == {"mu": None, "normal_angle": 0.03, "position": 0.0, "default": False}


# --------------------------------------------------------------------------------------------
# Guarantees
# --------------------------------------------------------------------------------------------


def test_a_guarantee_is_one_solution_in_the_desired_modes() -> None:
    """Unique in the desired modes: guaranteed; unique in other modes, ambiguous (even with the desired solution
    first) or no solution: not. The desired solution is found wherever it is listed."""
    a, b = _solution(("stick", "slide+")), _solution(("slide-", "slide+"))
    want = ["stick", "slide+"]
    assert mg.guaranteed(Prediction("unique", (a,)), want)
    assert mg.guaranteed(Prediction("unique", (a,)), tuple(want))
    assert not mg.guaranteed(Prediction("unique", (b,)), want)
    assert not mg.guaranteed(Prediction("ambiguous", (a, b)), want)
    assert not mg.guaranteed(Prediction("ambiguous", (b, a)), want)
    assert not mg.guaranteed(Prediction("none", ()), want)
    assert mg.desired_solution(Prediction("ambiguous", (b, a)), want) is a
    assert mg.desired_solution(Prediction("ambiguous", (a, b)), ("slide-", "slide+")) is b
    assert mg.desired_solution(Prediction("unique", (b,)), want) is None
    assert mg.desired_solution(Prediction("none", ()), want) is None


# --------------------------------------------------------------------------------------------
# First failure along a ray
# --------------------------------------------------------------------------------------------

RAY = np.array([0.5, -1.0])  # infinity norm 1: the plant t RAY has infinity norm t


def _below(a: float) -> Callable[[Array], bool]:
    return lambda x: float(np.max(np.abs(x))) < a


@pytest.mark.parametrize("a", [0.05, 0.7, 1.3, 1.99])
def test_first_failure_is_the_threshold_to_the_tolerance_from_below(a: float) -> None:
    """ok(t u) iff t < a (t_max = 2, 16 steps): the first failure is a, found from the holding side within tol,
    whether it lies before the first step, inside or in the last step."""
    t = mg._first_failure(_below(a), RAY, 2.0, 16, 1e-9)
    assert a - 1e-9 <= t < a and _below(a)(t * RAY)


def test_first_failure_examines_only_the_ray_up_to_t_max() -> None:
    """(0, t_max]: a failure only at the origin is not seen, a failure only beyond t_max is not either, and a
    predicate that holds everywhere gives t_max itself."""
    assert mg._first_failure(lambda x: bool(np.any(x)), RAY, 2.0, 16, 1e-9) == 2.0
    assert mg._first_failure(_below(2.1), RAY, 2.0, 16, 1e-9) == 2.0
    assert mg._first_failure(lambda x: True, RAY, 2.0, 16, 1e-9) == 2.0


def test_first_failure_finds_a_failing_stretch_around_the_first_step() -> None:
    """The predicate fails only on 0.1 < t < 0.15 (the first step, t = 0.125, falls inside): the first failure is
    0.1."""
    t = mg._first_failure(lambda x: not 0.1 < float(np.max(np.abs(x))) < 0.15, RAY, 2.0, 16, 1e-9)
    assert 0.1 - 1e-9 <= t <= 0.1


def test_first_failure_bisects_until_the_bracket_is_the_tolerance() -> None:
    """Steps of 1/8 and tol = 2^-10 (dyadic, so exact): the bracket after the first failing step halves 7 times to
    width 2^-10 and stops; the result is its holding end, the largest multiple of 2^-10 below a, after 1 + 7
    evaluations past the last holding step."""
    seen: list[float] = []

    def ok(x: Array) -> bool:
        seen.append(float(np.max(np.abs(x))))
        return seen[-1] < 0.7

    t = mg._first_failure(ok, RAY, 2.0, 16, 2.0 ** -10)
    assert t == math.floor(0.7 * 1024) / 1024
    assert len(seen) == 6 + 7  # steps 1/8 ... 6/8 (the first failing), then 7 halvings


# --------------------------------------------------------------------------------------------
# Boxes
# --------------------------------------------------------------------------------------------


def test_the_box_radius_is_sampled_as_documented() -> None:
    """Two dimensions, every point holding: rays from the origin through the 32 boundary points of the 9 x 9 grid
    of [-1, 1]^2, each scanned in 32 equal steps up to r_max, then the 21 x 21 grid of the box; the radius is r_max."""
    seen: list[Array] = []

    def ok(x: Array) -> bool:
        seen.append(np.array(x, dtype=float))
        return True

    assert mg.box_radius(ok, 2, 0.8, 1e-9) == 0.8
    g = np.linspace(-1.0, 1.0, 9)
    boundary = [(a, b) for a in g for b in g if max(abs(a), abs(b)) == 1.0]
    assert len(boundary) == 32 and len(seen) == 32 * 32 + 21 * 21
    rays = []
    for k in range(32):
        group = seen[32 * k:32 * (k + 1)]
        u = group[-1] / 0.8
        for j, x in enumerate(group, 1):
            np.testing.assert_allclose(x, 0.8 * j / 32 * u, rtol=0, atol=1e-15)
        rays.append(tuple(u))
    np.testing.assert_allclose(np.array(sorted(rays)), np.array(sorted(boundary)), rtol=0, atol=1e-15)
    c = np.linspace(-1.0, 1.0, 21)
    np.testing.assert_allclose(np.array(seen[32 * 32:]), 0.8 * np.array(list(itertools.product(c, c))),
                               rtol=0, atol=1e-15)


def test_the_box_check_excludes_every_failure_it_finds() -> None:
    """A failing patch off every ray (direction (1, 0.2), beyond infinity norm 0.2) is hit by the check grid at
    (0.5, 0.1) r and (1, 0.2) r: the radius is then below the smallest failing point found, not merely the last."""
    d = np.array([1.0, 0.2]) / math.hypot(1.0, 0.2)
    seen: list[tuple[float, bool]] = []

    def ok(x: Array) -> bool:
        n = float(np.linalg.norm(x))
        good = not (n > 0 and float(x @ d) > n * math.cos(1e-6) and float(np.max(np.abs(x))) > 0.2)
        seen.append((float(np.max(np.abs(x))), good))
        return good

    r = mg.box_radius(ok, 2, 0.8, 1e-9)
    fails = [n for n, good in seen if not good]
    assert fails and r < min(fails)


def test_the_box_check_is_bounded_to_eight_rounds_of_its_grid() -> None:
    """One dimension, holding only at the rays' 32 scan points of [-0.8, 0.8] (multiples of 0.025): every check
    point off them fails; the check gives up after at most 8 rounds of its 21 points, below every failure found."""
    seen: list[tuple[float, bool]] = []

    def ok(x: Array) -> bool:
        v = float(x[0])
        good = abs(v / 0.025 - round(v / 0.025)) < 1e-9
        seen.append((abs(v), good))
        return good

    r = mg.box_radius(ok, 1, 0.8, 1e-9)
    fails = [n for n, good in seen if not good]
    assert 0 < len(fails) <= 8 * 21 and r < min(fails)


# --------------------------------------------------------------------------------------------
# The margins of commands judged by the forward model
# --------------------------------------------------------------------------------------------

TABLE = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]


def _corner(goal: Callable[[tuple[float, float, float]], tuple[float, float, float]], mu: float = 0.3,
            phi: float = 0.3) -> Problem:
    """A 1 x 0.5 box standing on its corner 0 (at the origin) on the table, tilted by ``phi``."""
    v0 = rot(phi) @ np.array([-0.5, -0.25])
    start = (float(-v0[0]), float(-v0[1]), phi)
    return box_problem([TABLE], [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}], start,
                       goal(start), mu=mu)


def _slide(dx: float = 0.8) -> Callable[[tuple[float, float, float]], tuple[float, float, float]]:
    """The goal reached by sliding the start by ``dx`` along the table."""
    return lambda s: (s[0] + dx, s[1], s[2])


def _pivot(a: float) -> Callable[[tuple[float, float, float]], tuple[float, float, float]]:
    """The goal reached by rotating the start by ``a`` about the contact point (the origin)."""

    def goal(s: tuple[float, float, float]) -> tuple[float, float, float]:
        p = rot(a) @ np.array([s[0], s[1]])
        return (float(p[0]), float(p[1]), s[2] + a)

    return goal


def _sticking(mu: float, k: float) -> tuple[Problem, ContactState, Array]:
    """The corner pivoting in place (sticking), with the command whose reaction is lam_n n' + lam_t v_f, lam_n = 2,
    lam_t = 2k (B (v_c - v_t) + reaction = 0 with v_o = v_t)."""
    pr = _corner(_pivot(0.2), mu=mu)
    st = contact_state(pr)
    g = st.contacts[0]
    v_t = desired_velocity(st.contacts, pr.p1, pr.p2, 0.3)
    return pr, st, v_t - np.linalg.solve(st.damping, g.n_prime + k * g.v_f) * 2.0


def _holds(st: ContactState, v_c: Array, modes: tuple[str, ...], sc: Scenario | None = None) -> bool:
    return mg.guaranteed(predict(st if sc is None else perturb_state(st, sc), v_c), modes)


def _with_mu(st: ContactState, mu: float) -> ContactState:
    return replace(st, contacts=tuple(replace(g, mu=mu) for g in st.contacts))


def _exact_margin(ok: Callable[[float], bool], cap: float, n: int = 600) -> float:
    """The largest r <= cap with ok on [-r, r]: the nearer first failure on either side, from a scan of n points and
    a bisection to 1e-13."""
    best = cap
    for sg in (1.0, -1.0):
        prev = 0.0
        for x in np.linspace(0.0, cap, n + 1)[1:]:
            if not ok(sg * x):
                lo, hi = prev, float(x)
                while hi - lo > 1e-13:
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if ok(sg * mid) else (lo, mid)
                best = min(best, lo)
                break
            prev = float(x)
    return best


def _methods(mu_method: str) -> dict[str, str]:
    return {"mu_interval": mg.METHODS[mu_method], **{k: mg.METHODS[k] for k in ("normal_angle", "position",
                                                                                  "certified_scale")}}


def test_every_margin_of_a_sticking_pivot_from_first_principles() -> None:
    """A sticking contact with reaction lam_n = 2, lam_t = 0.3 and mu = 1: normal force 2, reserve mu 2 - 0.3, no
    sliding contact; it sticks for mu >= |lam_t| / lam_n = 0.15 up to the search limit; normal and position margins
    are the first failures of the forward model on either side; the default set is mu (1 -+ 0.2), 0.02 rad and
    0.01 times the size; its certified scale is guaranteed at every vertex and the limiting plant just outside fails."""
    pr, st, v_c = _sticking(1.0, 0.15)
    modes = ("stick",)
    m = mg.margins_from_state(st, v_c, modes, size=pr.size)
    assert (m.holds, m.exists, m.unique) == (True, True, True)
    assert m.min_normal_force == pytest.approx(2.0, abs=1e-12)
    assert m.sliding_speed_margin == math.inf
    assert m.stick_friction_margin == pytest.approx(1.0 * 2.0 - 0.3, abs=1e-12)
    for lo, hi in (m.mu_interval, m.mu_interval_exists):
        assert lo == pytest.approx(0.15, abs=1e-8) and hi == mg.MU_MAX
        assert _holds(_with_mu(st, lo), v_c, modes) and not _holds(_with_mu(st, lo - 2e-11), v_c, modes)
    ang = _exact_margin(lambda t: _holds(st, v_c, modes, Scenario(None, (t,), (0.0,))), math.pi / 4)
    pos = _exact_margin(lambda d: _holds(st, v_c, modes, Scenario(None, (0.0,), (d,))), pr.size)
    assert ang < math.pi / 4 and ang - 1e-7 <= m.normal_angle <= ang
    assert pos < pr.size and pos - 1e-7 * pr.size <= m.position <= pos
    assert m.certified_set == {"mu": [0.8, 1.2], "normal_angle": 0.02, "position": 0.01 * pr.size, "default": True}
    box, _ = mg.uncertainty_box(None, 1.0, 1, pr.size)
    s = m.certified_scale
    assert 0.5 < s < mg.SCALE_MAX
    for u in itertools.product((-1.0, 1.0), repeat=3):
        assert _holds(st, v_c, modes, box.scenario(s, np.array(u)))
    lim = m.limiting
    assert lim is not None and s < lim["scale"] <= s + RES
    plant = Scenario(lim["mu"], tuple(lim["normal_angle"]), tuple(lim["position"]))
    out = predict(perturb_state(st, plant), v_c)
    assert not mg.guaranteed(out, modes)
    assert lim["outcome"] == out.status and lim["modes"] == [list(x.modes) for x in out.solutions]
    assert m.modes == modes and m.methods == _methods("mu_interval")


def test_a_normal_margin_reaching_the_search_range_is_the_search_range() -> None:
    """With mu = 1 and the reaction along the normal, the reaction leaves the rotated cone only at a rotation of 45
    degrees: every rotation in the search range [-pi/4, pi/4] is guaranteed and the margin is pi/4 exactly."""
    pr, st, v_c = _sticking(1.0, 0.0)
    assert _exact_margin(lambda t: _holds(st, v_c, ("stick",), Scenario(None, (t,), (0.0,))), math.pi / 4,
                         400) == math.pi / 4
    m = mg.margins_from_state(st, v_c, ("stick",), size=pr.size)
    assert m.normal_angle == math.pi / 4


@pytest.mark.parametrize("size", [0.65, 1.0, 2.0])
def test_normal_and_position_margins_are_the_first_failures_to_their_tolerance(size: float) -> None:
    """A sliding corner: the margins are the nearer first failure of the forward model on either side, from below,
    within 1e-7 rad and 1e-7 times the size (the position's search range)."""
    pr = _corner(_slide())
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    m = mg.margins_from_state(st, cmd.v_c, cmd.desired_modes, size=size)
    ang = _exact_margin(lambda t: _holds(st, cmd.v_c, cmd.desired_modes, Scenario(None, (t,), (0.0,))), math.pi / 4)
    pos = _exact_margin(lambda d: _holds(st, cmd.v_c, cmd.desired_modes, Scenario(None, (0.0,), (d,))), size)
    assert ang - 1e-7 <= m.normal_angle <= ang
    assert pos - 1e-7 * size <= m.position <= pos
    assert m.certified_set["position"] == pytest.approx(0.01 * size, rel=1e-15)


def test_the_certified_scale_of_friction_alone_is_where_the_exact_interval_ends() -> None:
    """Only friction uncertain, mu in [0.1, 2] around 0.3: s times the set reaches mu = 0.3 + 1.7 s upward (downward it
    stays >= 0, inside the interval); so the scale is where that meets the exact interval's upper end, to the
    resolution from below, and the limiting plant has a friction just beyond that end and is not guaranteed."""
    unc = Uncertainty((0.1, 2.0))
    pr = replace(_corner(_slide()), uncertainty=unc)
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    m = mg.margins(pr, cmd.v_c)
    lo, hi = m.mu_interval
    assert lo == 0.0 and hi < mg.MU_MAX
    exact = (hi - 0.3) / 1.7
    assert exact - RES <= m.certified_scale < exact
    assert m.certified_set == {"mu": [0.1, 2.0], "normal_angle": 0.0, "position": 0.0, "default": False}
    lim = m.limiting
    assert lim is not None and lim["normal_angle"] == [0.0] and lim["position"] == [0.0]
    assert hi < lim["mu"] <= 0.3 + 1.7 * (m.certified_scale + RES)
    assert lim["mu"] == pytest.approx(0.3 + 1.7 * lim["scale"], rel=1e-12)
    out = predict(_with_mu(st, lim["mu"]), cmd.v_c)
    assert not mg.guaranteed(out, cmd.desired_modes)
    assert lim["outcome"] == out.status and lim["modes"] == [list(x.modes) for x in out.solutions]
    same = mg.margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size, uncertainty=unc)
    assert same == m


def test_margins_use_the_problem_size_and_margins_from_state_defaults_to_size_one() -> None:
    """Without [uncertainty] the default set's contact-point error is 0.01 times the object's size (the box's
    diameter, sqrt(1.25)) through margins(), and 0.01 for a prepared state given no size."""
    pr = _corner(_slide())
    assert pr.size == pytest.approx(math.sqrt(1.25), rel=1e-15)
    cmd = closed_form_command(pr)
    m = mg.margins(pr, cmd.v_c)
    assert m.certified_set["position"] == pytest.approx(0.01 * pr.size, rel=1e-15)
    assert m.certified_set["default"] is True
    st = contact_state(pr)
    m1 = mg.margins_from_state(st, cmd.v_c, cmd.desired_modes)
    assert m1.certified_set["position"] == 0.01


def test_a_command_without_the_desired_solution_has_no_margin_at_all() -> None:
    """Pulling the corner off the table: the outcome is unique (it separates) but not the desired slide: nothing holds
    or exists, forces and intervals are NaN, every margin 0, no limiting plant; the set and methods are reported."""
    pr = _corner(_slide())
    st = contact_state(pr)
    v_c = np.array([0.0, 1.0, 0.0])
    assert predict(st, v_c).status == "unique"
    m = mg.margins_from_state(st, v_c, ("slide+",), size=pr.size)
    assert (m.holds, m.exists, m.unique) == (False, False, True)
    assert all(math.isnan(x) for x in (m.min_normal_force, m.sliding_speed_margin, m.stick_friction_margin))
    assert all(math.isnan(x) for x in m.mu_interval + m.mu_interval_exists)
    assert (m.normal_angle, m.position, m.certified_scale, m.limiting) == (0.0, 0.0, 0.0, None)
    assert m.certified_set == {"mu": [0.24, 0.36], "normal_angle": 0.02, "position": 0.01 * pr.size, "default": True}
    assert m.modes == ("slide+",) and m.methods == _methods("mu_interval")


def test_a_contact_free_object_has_no_sticking_solution_and_the_default_friction_of_mu0_zero() -> None:
    """A contact-free object cannot be in the mode 'stick': no desired solution; its free motion is unique; the
    default set's friction interval is the one of mu0 = 0 (+-0.02, not below 0)."""
    st = contact_state(_corner(_slide()))
    free = ContactState((), st.damping, st.pose, st.rho)
    m = mg.margins_from_state(free, np.array([0.3, 0.1, 0.0]), ("stick",))
    assert (m.holds, m.exists, m.unique) == (False, False, True)
    assert m.certified_set == {"mu": [0.0, 0.02], "normal_angle": 0.02, "position": 0.01, "default": True}


def test_a_desired_solution_beside_others_exists_but_has_no_guaranteed_margin() -> None:
    """The wedging peg's closed form: its desired sliding exists beside a jam (ambiguous): exists, not holds, not
    unique; the forces and speeds are those of the desired solution; the existence interval contains the nominal
    mu, the guaranteed one is NaN; no box, no scale, no limiting plant; methods exact (two contacts)."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-wedging-mu1.toml")
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    pred = predict(st, cmd.v_c)
    sol = mg.desired_solution(pred, cmd.desired_modes)
    assert pred.status == "ambiguous" and sol is not None
    m = mg.margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size)
    assert (m.holds, m.exists, m.unique) == (False, True, False)
    assert m.min_normal_force == pytest.approx(float(np.min(sol.lam_n)), rel=1e-12)
    senses = [1 if mode == "slide+" else -1 for mode in cmd.desired_modes]
    assert m.sliding_speed_margin == pytest.approx(min(sg * float(g.v_f @ sol.v_o)
                                                       for sg, g in zip(senses, st.contacts, strict=True)), rel=1e-12)
    assert m.stick_friction_margin == math.inf
    assert all(math.isnan(x) for x in m.mu_interval)
    lo, hi = m.mu_interval_exists
    assert lo <= pr.mu <= hi
    assert mg.desired_solution(predict(_with_mu(st, hi), cmd.v_c), cmd.desired_modes) is not None
    assert (m.normal_angle, m.position, m.certified_scale, m.limiting) == (0.0, 0.0, 0.0, None)
    assert m.certified_set == {"mu": [0.8, 1.2], "normal_angle": 0.02, "position": 0.01 * pr.size, "default": True}
    assert m.modes == cmd.desired_modes and m.methods == _methods("mu_interval")


def test_the_reported_friction_method_is_the_one_used(monkeypatch: pytest.MonkeyPatch) -> None:
    """When the friction interval is sampled (more than two contacts; stood in for here), the methods say so."""
    pr = _corner(_slide())
    cmd = closed_form_command(pr)
    st = contact_state(pr)
    monkeypatch.setattr(mg, "mu_interval", lambda state, v_c, pred, mu0, **_: ((0.0, mg.MU_MAX), False))
    m = mg.margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size)
    assert m.methods == _methods("mu_interval_sampled")
    assert m.mu_interval == (0.0, mg.MU_MAX)


@pytest.mark.parametrize("factor", [0.5, 2.0])
def test_a_goal_within_the_geometric_tolerance_is_the_start(factor: float) -> None:
    """The goal 0.5 x the problem's tolerance (1e-6 size) away is the start (no motion: IllPosedError); 2 x away it
    is a motion to judge."""
    tol = _corner(_slide(0.0)).tol
    pr = _corner(_slide(factor * tol))
    if factor < 1:
        with pytest.raises(IllPosedError, match="already at the goal"):
            mg.margins(pr, np.array([1.0, -0.5, 0.0]))
    else:
        assert isinstance(mg.margins(pr, np.array([1.0, -0.5, 0.0])), mg.Margins)


def test_a_malformed_command_is_refused_by_name() -> None:
    """v_c must be 3 numbers: the error names it."""
    with pytest.raises(InputError, match="^v_c must have shape"):
        mg.margins(_corner(_slide()), np.array([1.0, 2.0]))


# --------------------------------------------------------------------------------------------
# Intervals: the bisection's tolerance
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("lo", "hi", "bp"), [
    (0.0, 0.5, 0.25),     # a range inside [-1, 1]: tol = rel_tol
    (0.0, 8.0, 4.0),      # tol = rel_tol * |hi|
    (-8.0, 0.0, -4.0),    # tol = rel_tol * |lo|
])
def test_an_open_end_is_bisected_to_the_tolerance_relative_to_the_search_range(lo: float, hi: float,
                                                                                bp: float) -> None:
    """x0 = 0 at one search limit, the predicate holding on the piece up to the breakpoint bp and failing from it on:
    evaluated at x0, at the piece's middle and at bp, then bisected in the half piece (mid, bp) of dyadic width w
    until the bracket is within tol = rel_tol max(1, |lo|, |hi|) (rel_tol = 2^-20: exact), log2(w / tol) halvings;
    the open end is within tol below bp, holding; the other end is x0."""
    seen: list[float] = []

    def pred(x: float) -> bool:
        seen.append(x)
        return x < bp if bp > 0 else x > bp

    rel = 2.0 ** -20
    tol = rel * max(1.0, abs(lo), abs(hi))
    iv = mg.interval_around(pred, 0.0, lo, hi, [bp], rel_tol=rel)
    assert iv is not None
    assert len(seen) == 3 + round(math.log2(abs(bp / 2) / tol))
    assert seen[:3] == [0.0, bp / 2, bp]
    got = iv[1] if bp > 0 else iv[0]
    assert 0 < abs(bp - got) <= tol and pred(got)
    assert (iv[0] if bp > 0 else iv[1]) == 0.0


def _mu_evaluations(st: ContactState, v_c: Array, mu0: float) -> tuple[list[float], tuple[float, float], bool]:
    seen: list[float] = []

    def pred(s: ContactState) -> bool:
        assert len({g.mu for g in s.contacts}) == 1  # one friction coefficient for every contact
        seen.append(float(s.contacts[0].mu))
        return True

    iv, exact = mg.mu_interval(st, v_c, pred, mu0)
    return seen, iv, exact


def test_the_exact_friction_interval_evaluates_only_breakpoints_and_piece_middles() -> None:
    """Two contacts: the forward model is asked at the nominal mu, at 0, MU_MAX and every breakpoint of the mode
    conditions (mu_breakpoints), and in the middle of every piece between them (the nominal splitting its piece),
    nothing else."""
    st = box_state(0.3)
    v_c = np.array([0.4, -1.0, 0.1])
    seen, iv, exact = _mu_evaluations(st, v_c, 0.3013)
    assert exact is True and iv == (0.0, mg.MU_MAX)
    bps = [b for b in mu_breakpoints(st, v_c, mg.MU_MAX) if 0.0 < b < mg.MU_MAX]
    assert bps
    pts = sorted({0.0, mg.MU_MAX, 0.3013, *bps})  # the nominal splits its piece
    mids = [0.5 * (a + b) for a, b in itertools.pairwise(pts)]
    assert sorted(seen) == pytest.approx(sorted([*pts, *mids]), abs=1e-15)


def test_the_sampled_friction_interval_evaluates_the_2001_point_scan() -> None:
    """Three contacts: the breakpoints are the 2001-point scan of [0, MU_MAX] (steps of 0.005), each point and the
    middle of each step asked once, besides the nominal mu (off the scan)."""
    st = random_state(np.random.default_rng(7), 3)
    seen, iv, exact = _mu_evaluations(st, np.array([0.3, -1.0, 0.2]), 0.3013)
    assert exact is False and iv == (0.0, mg.MU_MAX)
    grid = np.array(sorted([*np.linspace(0.0, mg.MU_MAX, 2001), 0.3013]))  # the nominal splits its step
    want = sorted([*grid, *(0.5 * (grid[1:] + grid[:-1]))])
    assert len(seen) == len(want)
    np.testing.assert_allclose(sorted(seen), want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("mu0", [0.2, 0.3, 0.45, 0.5])
def test_the_friction_interval_is_the_one_around_the_nominal_friction(mu0: float) -> None:
    """Three contacts (breakpoints: the scan's multiples of 0.005), a predicate holding for mu in [0.2, 0.5] and
    failing elsewhere (it changes at breakpoints only): around any nominal mu inside, the interval is [0.2, 0.5]
    with both closed ends kept exactly."""
    st = random_state(np.random.default_rng(7), 3)
    (lo, hi), exact = mg.mu_interval(st, np.array([0.3, -1.0, 0.2]), lambda s: 0.2 <= s.contacts[0].mu <= 0.5, mu0)
    assert exact is False and (lo, hi) == (0.2, 0.5)
