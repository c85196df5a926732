"""The bisection of :func:`synth.commands.degrade.degraded_command` on predicates whose answer is known exactly.

The robust QP is replaced by an oracle: over the fraction ``s`` of the set (0 for the nominal QP, 1 for the set
itself, ``s`` for ``uncertainty.scaled(s, mu0)``) it succeeds iff ``s <= s_star``, and raises a SolverError at
chosen fractions. Every call is recorded, so what the bisection tries, how often, with which keywords and what it
returns can be checked against the definition: bisection of ``[0, 1]`` (or ``[0, hint]`` below a hint that fails)
to :data:`SCALE_RESOLUTION`, the largest fraction reached that holds; a hint that holds gives itself or
:data:`HINT_STEP` more (capped at ``1 - SCALE_RESOLUTION``); no fraction at all gives the nominal QP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from synth.commands import degrade
from synth.commands.degrade import HINT_STEP, SCALE_RESOLUTION, degraded_command
from synth.commands.result import Command
from synth.errors import IllPosedError, InfeasibleError, SolverError
from synth.model.problem import Uncertainty

#: Bisection steps from [0, 1] to a bracket of width SCALE_RESOLUTION = 2^-5.
DEPTH = round(math.log2(1.0 / SCALE_RESOLUTION))
#: A two-contact state: only the contacts' friction coefficients are read (the first one is the nominal mu).
STATE: Any = SimpleNamespace(contacts=(SimpleNamespace(mu=0.3), SimpleNamespace(mu=0.7)))
P2 = np.array([1.0, -2.0, 0.5])
SPEED, PUSH, BETA, SOLVER, TOL = 0.7, 0.3, (2.0, 5.0), "fake-backend", 1e-7


@dataclass(frozen=True)
class Scaled:
    """The set shrunk to the fraction ``s`` about the nominal friction ``mu0``."""

    s: float
    mu0: float


class FakeSet:
    """An uncertainty set whose scaled copies record their fraction and nominal friction."""

    def scaled(self, s: float, mu_nominal: float) -> Scaled:
        """The fraction ``s`` of the set about ``mu_nominal``."""
        return Scaled(s, mu_nominal)


WHOLE: Any = FakeSet()


class Oracle:
    """Stand-in for ``synthesize_from_state`` (its keywords and defaults): the robust QP over the fraction ``s``
    holds iff ``s <= s_star``; a SolverError at each fraction in ``solver_fails``; the command's ``v_c[0]`` is the
    fraction it was synthesized for."""

    def __init__(self, s_star: float, solver_fails: tuple[float, ...] = (), nominal_error: Exception | None = None):
        self.s_star = s_star
        self.solver_fails = solver_fails
        self.nominal_error = nominal_error
        self.calls: list[dict[str, Any]] = []

    @staticmethod
    def fraction(u: Any) -> float:
        """The fraction of the set ``u`` stands for."""
        if u is None:
            return 0.0
        if u is WHOLE:
            return 1.0
        assert isinstance(u, Scaled)
        return u.s

    def __call__(self, state: Any, p2: Any, *, speed: float, push: float, beta: tuple[float, ...] = (1.0, 1.0),
                 uncertainty: Any = None, solver: str | None = None, tol: float = 1e-12,
                 predict: bool = True) -> Command:
        """Record the call; the command over the fraction it asks for, or the error the oracle gives there."""
        self.calls.append({"state": state, "p2": p2, "speed": speed, "push": push, "beta": beta,
                           "uncertainty": uncertainty, "solver": solver, "tol": tol, "predict": predict})
        s = self.fraction(uncertainty)
        if uncertainty is None and self.nominal_error is not None:
            raise self.nominal_error
        if s in self.solver_fails:
            raise SolverError("fake", f"cycling at {s!r}")
        if s > self.s_star:
            raise InfeasibleError(f"{s!r} of the set cannot be met")
        v = np.array([s, 0.0, 0.0])
        return Command(method="qp", v_c=v, v_t=v.copy(), v_f=np.zeros(3), desired_modes=("stick", "stick"))

    @property
    def tried(self) -> list[float]:
        """The fractions solved for, in order."""
        return [self.fraction(c["uncertainty"]) for c in self.calls]


def _run(monkeypatch: pytest.MonkeyPatch, oracle: Oracle, **kw: Any) -> Command:
    monkeypatch.setattr(degrade, "synthesize_from_state", oracle)
    args: dict[str, Any] = {"speed": SPEED, "push": PUSH, "beta": BETA, "uncertainty": WHOLE} | kw
    return degraded_command(STATE, P2, **args)


def _largest_grid_fraction(s_star: float) -> float:
    """The largest k * SCALE_RESOLUTION (0 <= k < 32) not above s_star."""
    return max(k * SCALE_RESOLUTION for k in range(round(1.0 / SCALE_RESOLUTION)) if k * SCALE_RESOLUTION <= s_star)


def _failure_fractions(cmd: Command) -> list[float]:
    return [float(f.split(" of the set")[0]) for f in cmd.details["solver_failures"]]


BELOW = math.nextafter  # BELOW(x, 0.0): the float just below x


@pytest.mark.parametrize("s_star", [1.0, 1.5])
@pytest.mark.parametrize("hint", [None, 0.5])
def test_a_whole_set_that_holds_is_the_command_after_one_solve(monkeypatch: pytest.MonkeyPatch, s_star: float,
                                                                hint: float | None) -> None:
    """The whole set (passed as given, not rescaled) is tried first; when it holds it is the command: one solve,
    set_scale 1, not degraded."""
    oracle = Oracle(s_star)
    cmd = _run(monkeypatch, oracle, hint=hint)
    assert len(oracle.calls) == 1 and oracle.calls[0]["uncertainty"] is WHOLE
    assert cmd.details["set_scale"] == 1.0 and cmd.v_c[0] == 1.0
    assert "degraded" not in cmd.details and "solver_failures" not in cmd.details


@pytest.mark.parametrize("s_star", [BELOW(1.0, 0.0), 0.75, 0.5, BELOW(0.5, 0.0), 0.3, 0.25, BELOW(0.25, 0.0),
                                    3 / 32, BELOW(3 / 32, 0.0), 3 / 64, 1 / 32])
def test_the_bisection_reaches_the_largest_grid_fraction_that_holds(monkeypatch: pytest.MonkeyPatch,
                                                                     s_star: float) -> None:
    """Without a hint, the whole set then log2(1/SCALE_RESOLUTION) midpoints of [0, 1], each a multiple of the
    resolution strictly inside (0, 1); the result is the largest multiple of the resolution not above s_star (within
    one resolution of it), and the command is the one synthesized at that fraction."""
    oracle = Oracle(s_star)
    cmd = _run(monkeypatch, oracle)
    expected = _largest_grid_fraction(s_star)
    assert expected > 0.0
    assert cmd.details["set_scale"] == expected and cmd.v_c[0] == expected
    assert expected <= s_star < expected + SCALE_RESOLUTION
    assert oracle.calls[0]["uncertainty"] is WHOLE and len(oracle.calls) == 1 + DEPTH
    for s in oracle.tried[1:]:
        assert 0.0 < s < 1.0 and (s / SCALE_RESOLUTION).is_integer()
    assert isinstance(cmd.details["degraded"], str) and "solver_failures" not in cmd.details


@pytest.mark.parametrize("s_star", [BELOW(1 / 32, 0.0), 1 / 64, 0.0])
def test_no_fraction_down_to_the_resolution_falls_back_to_the_nominal_qp(monkeypatch: pytest.MonkeyPatch,
                                                                           s_star: float) -> None:
    """Below one resolution every midpoint fails: after them the nominal QP (no uncertainty), set_scale 0, with
    a 'degraded' note naming the nominal QP."""
    oracle = Oracle(s_star)
    cmd = _run(monkeypatch, oracle)
    assert len(oracle.calls) == 2 + DEPTH and oracle.calls[-1]["uncertainty"] is None
    assert all(0.0 < s < 1.0 for s in oracle.tried[1:-1])
    assert cmd.details["set_scale"] == 0.0 and cmd.v_c[0] == 0.0
    assert isinstance(cmd.details["degraded"], str) and "nominal" in cmd.details["degraded"]
    assert "solver_failures" not in cmd.details


def test_a_nominal_qp_that_fails_too_is_raised(monkeypatch: pytest.MonkeyPatch) -> None:
    """When not even the nominal QP has a command, its error is raised (not a refusal of the set)."""
    with pytest.raises(IllPosedError):
        _run(monkeypatch, Oracle(0.0, nominal_error=IllPosedError("the contact cannot be maintained")))


@pytest.mark.parametrize(("hint", "s_star", "tried", "expected"), [
    (0.5, 0.625, [0.5, 0.625], 0.625),                 # hint + HINT_STEP holds exactly on the threshold
    (0.5, BELOW(0.625, 0.0), [0.5, 0.625], 0.5),       # ... and fails just above it
    (0.5, 0.5, [0.5, 0.625], 0.5),                     # the hint on the threshold
    (0.9, 0.99, [0.9, 31 / 32], 31 / 32),              # the step capped at 1 - SCALE_RESOLUTION
    (0.9, BELOW(31 / 32, 0.0), [0.9, 31 / 32], 0.9),
    (31 / 32, 0.99, [31 / 32], 31 / 32),               # cap == hint: no second solve
    (0.98, 0.99, [0.98], 0.98),                        # cap < hint: no second solve, the hint kept
    (1 / 32, 0.2, [1 / 32, 5 / 32], 5 / 32),           # the smallest hint used
])
def test_a_hint_that_holds_gives_itself_or_one_step_more(monkeypatch: pytest.MonkeyPatch, hint: float, s_star: float,
                                                          tried: list[float], expected: float) -> None:
    """A hint that holds: the fraction min(1 - SCALE_RESOLUTION, hint + HINT_STEP) is tried when above the hint and
    returned if it holds, else the hint; no bisection."""
    up = min(1.0 - SCALE_RESOLUTION, hint + HINT_STEP)
    assert tried == ([hint, up] if up > hint else [hint])
    oracle = Oracle(s_star)
    cmd = _run(monkeypatch, oracle, hint=hint)
    assert oracle.tried == [1.0, *tried] and oracle.calls[0]["uncertainty"] is WHOLE
    assert cmd.details["set_scale"] == expected and cmd.v_c[0] == expected
    assert isinstance(cmd.details["degraded"], str) and "solver_failures" not in cmd.details


@pytest.mark.parametrize(("hint", "s_star", "halvings"), [
    (0.5, 0.3, 4), (0.5, BELOW(0.25, 0.0), 4), (0.6, 0.3, 5), (0.3, 0.1, 4), (0.6, BELOW(0.6, 0.0), 5),
    (0.5, 0.0, 4), (1 / 32, 0.0, 0),
])
def test_a_hint_that_fails_bounds_the_bisection_from_above(monkeypatch: pytest.MonkeyPatch, hint: float,
                                                            s_star: float, halvings: int) -> None:
    """A hint that fails: bisection of [0, hint], ceil(log2(hint / SCALE_RESOLUTION)) midpoints, all below the
    hint; the result holds and is within one resolution of s_star (the nominal QP when no midpoint holds)."""
    assert halvings == max(0, math.ceil(math.log2(hint / SCALE_RESOLUTION) - 1e-12))
    oracle = Oracle(s_star)
    cmd = _run(monkeypatch, oracle, hint=hint)
    s = cmd.details["set_scale"]
    nominal = s_star < SCALE_RESOLUTION
    assert oracle.tried[:2] == [1.0, hint] and len(oracle.calls) == 2 + halvings + nominal
    assert all(0.0 < t < hint for t in oracle.tried[2:2 + halvings])
    assert s <= s_star < s + SCALE_RESOLUTION and cmd.v_c[0] == s
    assert (s == 0.0) == nominal and (oracle.calls[-1]["uncertainty"] is None) == nominal


@pytest.mark.parametrize("hint", [BELOW(SCALE_RESOLUTION, 0.0), 0.0, -0.5, 1.0, 1.5, math.nan])
@pytest.mark.parametrize("s_star", [0.3, 0.0])
def test_a_hint_outside_resolution_to_one_is_ignored(monkeypatch: pytest.MonkeyPatch, hint: float,
                                                     s_star: float) -> None:
    """A hint below SCALE_RESOLUTION or not below 1 is not tried: the same solves and result as without one."""
    plain = Oracle(s_star)
    expected = _run(monkeypatch, plain)
    hinted = Oracle(s_star)
    cmd = _run(monkeypatch, hinted, hint=hint)
    assert hinted.tried == plain.tried and cmd.details["set_scale"] == expected.details["set_scale"]


@pytest.mark.parametrize(("fails", "s_star", "hint", "expected"), [
    ((1.0,), 0.3, None, 9 / 32),            # at the whole set, then the bisection as usual
    ((0.5,), 0.7, None, 15 / 32),           # a failing midpoint bounds the bisection like an infeasible one
    ((1.0, 0.5), 0.0, None, 0.0),           # ... down to the nominal QP, which keeps the list
    ((1.0,), 0.7, 0.5, 0.625),              # at the whole set, a hint and its step that hold
    ((0.625,), 0.7, 0.5, 0.5),              # at the hint's step: the hint
    ((0.5,), 0.7, 0.5, 15 / 32),            # at the hint: bisection below it
])
def test_solver_failures_count_as_not_met_and_are_listed_with_their_fraction(
        monkeypatch: pytest.MonkeyPatch, fails: tuple[float, ...], s_star: float, hint: float | None,
        expected: float) -> None:
    """A SolverError at a fraction is 'cannot be met' there (a smaller fraction is tried) and is kept, in the order
    met, in details['solver_failures'] as that fraction and the error's message."""
    oracle = Oracle(s_star, solver_fails=fails)
    cmd = _run(monkeypatch, oracle, hint=hint)
    assert cmd.details["set_scale"] == expected and cmd.v_c[0] == expected
    failures = cmd.details["solver_failures"]
    assert isinstance(failures, list) and all(isinstance(f, str) for f in failures)
    assert _failure_fractions(cmd) == pytest.approx(list(fails), abs=1e-3)
    for f, s in zip(failures, fails, strict=True):
        assert str(SolverError("fake", f"cycling at {s!r}")) in f
    assert [t for t in oracle.tried if t in fails] == list(fails)


def test_the_scaled_sets_are_about_the_first_contacts_friction(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every fraction of the set is scaled about the first contact's mu (0.3), not another contact's."""
    oracle = Oracle(0.3)
    _run(monkeypatch, oracle, hint=0.6)
    scaled = [c["uncertainty"] for c in oracle.calls if isinstance(c["uncertainty"], Scaled)]
    assert len(scaled) == len(oracle.calls) - 1 and all(u.mu0 == 0.3 for u in scaled)


def test_the_whole_set_is_the_given_set_exactly(monkeypatch: pytest.MonkeyPatch) -> None:
    """The first solve is over the given set itself, not its rescaling by 1 (which moves a friction bound by an
    ulp: 0.3 + (0.9 - 0.3) != 0.9)."""
    u = Uncertainty((0.1, 0.9), 0.05, 0.01)
    assert u.scaled(1.0, 0.3) != u
    seen: list[Any] = []

    def full_set_holds(state: Any, p2: Any, **kw: Any) -> Command:
        seen.append(kw["uncertainty"])
        return Oracle(1.0)(state, p2, **(kw | {"uncertainty": WHOLE}))

    monkeypatch.setattr(degrade, "synthesize_from_state", full_set_holds)
    cmd = degraded_command(STATE, P2, speed=SPEED, push=PUSH, beta=BETA, uncertainty=u)
    assert seen == [u] and cmd.details["set_scale"] == 1.0


@pytest.mark.parametrize("predict", [True, False])
@pytest.mark.parametrize(("s_star", "hint"), [(0.0, 0.5), (0.7, 0.5), (0.3, None), (0.0, None)])
def test_every_keyword_reaches_every_solve_unchanged(monkeypatch: pytest.MonkeyPatch, predict: bool, s_star: float,
                                                     hint: float | None) -> None:
    """The state, goal, speed, push, beta, solver, tol and predict of the call reach every solve - the whole set,
    the hint, the bisection and the nominal QP - as given."""
    oracle = Oracle(s_star)
    _run(monkeypatch, oracle, solver=SOLVER, tol=TOL, predict=predict, hint=hint)
    for c in oracle.calls:
        assert c["state"] is STATE and c["p2"] is P2
        assert (c["speed"], c["push"], c["beta"], c["solver"], c["tol"]) == (SPEED, PUSH, BETA, SOLVER, TOL)
        assert c["predict"] is predict
    assert (oracle.calls[-1]["uncertainty"] is None) == (s_star == 0.0)


@pytest.mark.parametrize(("s_star", "hint"), [(0.0, None), (0.3, None), (0.7, 0.5)])
def test_by_default_every_solve_attaches_the_prediction(monkeypatch: pytest.MonkeyPatch, s_star: float,
                                                        hint: float | None) -> None:
    """Like synthesize_from_state, the default asks every solve for the forward prediction (predict=True)."""
    oracle = Oracle(s_star)
    _run(monkeypatch, oracle, hint=hint)
    assert all(c["predict"] is True for c in oracle.calls)
