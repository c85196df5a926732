"""Physics has no preferred units, and a command is continuous in its input except where the physics switches."""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth import load_problem
from synth.commands.closed_form import closed_form_command
from synth.commands.synthesize import synthesize
from synth.errors import SynthError
from synth.io.problem_file import make_problem, read_toml
from synth.model.polygon import Polygon
from synth.model.problem import Pose, Uncertainty

from ..strategies import SETTINGS, scenarios

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.toml"))
B_SCALES = [1e-9, 1e-6, 1e-3, 1e3, 1e6, 1e9]
L_SCALES = [1e-6, 1e-3, 1e3, 1e6]
UNC = Uncertainty(mu=None, normal_angle=0.01, position=0.002)


def _methods(problem):
    """The three commands whose invariance is promised: closed form, nominal QP, robust QP."""
    unc = problem.uncertainty or replace(UNC, position=UNC.position * problem.size)
    return {
        "closed-form": lambda p: closed_form_command(p, predict=False).v_c,
        "nominal QP": lambda p: synthesize(p, nominal=True, predict=False).v_c,
        "robust QP": lambda p, u=unc: synthesize(replace(p, uncertainty=_scaled_u(u, p.size / problem.size)),
                                                 predict=False, require_unique=False).v_c,
    }


def _scaled_u(u, s):
    return replace(u, position=u.position * s)


def _with_damping_scale(p, s):
    return replace(p, damping=p.damping * s)


def _with_length_scale(p, s):
    """Every length, speed and push times ``s`` (angles, friction and B unchanged)."""
    c = p.command
    return replace(p, mobile=Polygon(p.mobile.vertices * s), fixed=tuple(Polygon(f.vertices * s) for f in p.fixed),
                   start=Pose(p.start.x * s, p.start.y * s, p.start.phi),
                   goal=Pose(p.goal.x * s, p.goal.y * s, p.goal.phi), rho=p.rho * s,
                   command=replace(c, speed=c.speed * s, push=c.push * s),
                   uncertainty=None if p.uncertainty is None else _scaled_u(p.uncertainty, s))


def _check_damping_invariance(problem):
    for name, f in _methods(problem).items():
        try:
            v0 = f(problem)
        except SynthError:
            continue
        for s in B_SCALES:
            v = f(_with_damping_scale(problem, s))
            assert np.linalg.norm(v - v0) <= 1e-6 * np.linalg.norm(v0), (name, s, v, v0)


def _check_length_invariance(problem):
    for name, f in _methods(problem).items():
        try:
            v0 = f(problem)
        except SynthError:
            continue
        for s in L_SCALES:
            v = f(_with_length_scale(problem, s))
            assert np.linalg.norm(v / s - v0) <= 1e-6 * np.linalg.norm(v0), (name, s, v / s, v0)


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_commands_of_problem_files_do_not_depend_on_the_scale_of_b(path):
    """B -> s B (s in 1e-9 ... 1e9) leaves the closed-form, nominal-QP and robust-QP commands unchanged."""
    _check_damping_invariance(load_problem(path))


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_commands_of_problem_files_scale_with_the_lengths(path):
    """Every length, speed and push times s (1e-6 ... 1e6) scales every command by s."""
    _check_length_invariance(load_problem(path))


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 25})
@given(sc=scenarios(n_contacts=1) | scenarios(n_contacts=2))
def test_random_commands_do_not_depend_on_the_scale_of_b(sc):
    """Random one- and two-contact problems: B -> s B leaves every command unchanged (1e-6 relative)."""
    _check_damping_invariance(sc.problem)


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 25})
@given(sc=scenarios(n_contacts=1) | scenarios(n_contacts=2))
def test_random_commands_scale_with_the_lengths(sc):
    """Random one- and two-contact problems: lengths, speed and push times s scale every command by s."""
    _check_length_invariance(sc.problem)


def test_qp_command_holds_on_a_table_at_any_damping():
    """A corner on a table with B = 1e8 I (and 1e-8 I): the QP still presses (|v_f| = push, not 1e-11) and the
    forward model keeps the contact (issue 10, finding 2; the old QP separated or was 'unbounded')."""
    base = load_problem(ROOT / "problems" / "corner-slow-slide-uncertain.toml")
    for b in (1e-8, 1.0, 1e8):
        p = replace(base, damping=np.eye(3) * b, uncertainty=None)
        cmd = synthesize(p)
        assert np.linalg.norm(cmd.v_f) == pytest.approx(p.command.push, rel=1e-6)
        assert cmd.predicted.status == "unique" and cmd.predicted.solutions[0].modes == cmd.desired_modes


def _perturbed(data, eps, rng):
    d = copy.deepcopy(data)

    def pv(vs):
        return [[x * (1 + eps * rng.uniform(-1, 1)) + eps * rng.uniform(-1, 1) for x in v] for v in vs]

    d["mobile"]["vertices"] = pv(d["mobile"]["vertices"])
    for f in d["fixed"]:
        f["vertices"] = pv(f["vertices"])
    for k in ("start", "goal"):
        for c in ("x", "y", "phi"):
            if c in d[k]:
                d[k][c] = d[k][c] * (1 + eps * rng.uniform(-1, 1)) + eps * rng.uniform(-1, 1)
    d["mu"] = d["mu"] * (1 + eps * rng.uniform(-1, 1))
    return d


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_commands_change_by_at_most_1e6_under_1e12_perturbations(path):
    """Vertices, poses and mu perturbed by 1e-12 (relative and absolute) change no command by more than 1e-6
    relative: no branch is decided by round-off."""
    data = read_toml(path)
    p0 = make_problem(data, str(path))
    rng = np.random.default_rng(3)
    for name, f in _methods(p0).items():
        try:
            v0 = f(p0)
        except SynthError:
            continue
        for _ in range(5):
            v = f(make_problem(_perturbed(data, 1e-12, rng), str(path)))
            assert np.linalg.norm(v - v0) <= 1e-6 * np.linalg.norm(v0), (name, v, v0)


def test_a_pure_rotation_about_the_contact_is_a_reported_tie_not_round_off():
    """The tilted corner's desired motion is a pure rotation about the contact point: moving one vertex by
    1e-12 used to change the closed form by 32 % (the cone edge picked by the sign of round-off, issue 10
    finding 4); now the command is the same, and says it is a tie."""
    data = read_toml(ROOT / "problems" / "corner-on-table-tilted.toml")
    a = closed_form_command(make_problem(data))
    d2 = copy.deepcopy(data)
    d2["mobile"]["vertices"][0] = [-0.500000000001, -0.25]
    b = closed_form_command(make_problem(d2))
    assert a.details["tie"] and a.details["ties"] == [0] and a.desired_modes == ("stick",)
    assert np.linalg.norm(b.v_c - a.v_c) <= 1e-9 * np.linalg.norm(a.v_c)
    assert a.details["edges"] == b.details["edges"] == ["e_plus"]


@settings(**SETTINGS)
@given(sc=scenarios(n_contacts=1), t=st.floats(-1.0, 1.0))
def test_the_tie_rule_is_prop_6_away_from_ties(sc, t):
    """Away from a tie the closed form's edge is the paper's: e_minus iff v_t . t_p > 0 (the sign of the sliding
    speed decides, because v_f . t_p > 0 in the tangent plane)."""
    try:
        cmd = closed_form_command(sc.problem, predict=False)
    except SynthError:
        return
    from synth.geometry.contact import contact_geometries

    (g,) = contact_geometries(sc.problem)
    assert float(g.v_f @ g.t_p) > 0
    vtp = float(cmd.v_t @ g.t_p)
    if abs(vtp) > 1e-6 * np.linalg.norm(cmd.v_t):
        assert cmd.details["edges"] == (["e_minus"] if vtp > 0 else ["e_plus"])
        assert not cmd.details["tie"]


@pytest.mark.parametrize(("B", "ok"), [(np.diag([1e6, 1e-6, 1.0]), False), (np.diag([1e4, 1e-4, 1.0]), True),
                                       (np.diag([1.0, 1.0, 1.0000001e8]), False), (np.diag([1.0, 1.0, 9.9e7]), True)])
def test_damping_whose_condition_number_makes_the_command_meaningless_is_rejected(B, ok):
    """A damping matrix with condition number above 1e8 is rejected with that number in the message (issue 10,
    finding 2: diag(1e6, 1e-6, 1) passed validation and the QP failed); below it, it is accepted."""
    from synth.errors import ProblemFileError

    data = read_toml(ROOT / "problems" / "box-on-table.toml")
    data["damping"] = B.tolist()
    if ok:
        assert np.array_equal(make_problem(data).damping, B)
    else:
        with pytest.raises(ProblemFileError, match=r"damping = .* has condition number 1e\+(12|08) > 1e\+08"):
            make_problem(data, "b.toml")
