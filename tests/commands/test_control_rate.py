"""The control-rate paths of synth.Controller: the closed form and the nominal QP from a pose on plain floats, the QP's
certified KKT point against daqp on the same QP, and the forward model from plain floats."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from synth import Controller, Pose, load_problem
from synth.commands.qp.build import check_pair_presses
from synth.commands.qp.fast_nominal import two_contact_command_scalars
from synth.commands.qp.kkt_point import NAME, PIVOT_REL, _gram_solve, _never_pressed, kkt_point
from synth.commands.qp.nominal import nominal_parts
from synth.commands.qp.tracking import synthesize_from_state
from synth.errors import SynthError
from synth.forward.fast import predict_fast, predict_floats, predict_status_floats
from synth.geometry.contact import contact_geometry
from synth.geometry.state import ContactState
from tests.forward.states import random_state

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = sorted(p for p in (ROOT / "problems").glob("*.toml") if 1 <= len(load_problem(p).contacts) <= 2)


def _poses(pr, n: int, seed: int) -> list[Pose]:
    """The start, ``n`` poses within ``1e-3 size`` of it and ``n // 4`` within ``0.1 size`` (some ill-posed)."""
    rng = np.random.default_rng(seed)
    s, p = pr.size, pr.start
    near = rng.normal(size=(n, 3)) * np.array([1e-3 * s, 1e-3 * s, 1e-3])
    far = rng.normal(size=(n // 4, 3)) * np.array([0.1 * s, 0.1 * s, 0.3])
    return [p] + [Pose(p.x + a, p.y + b, p.phi + c) for a, b, c in np.vstack([near, far]).tolist()]


def _outcome(f):
    """``f()``'s command as plain data, or the error's type and message."""
    try:
        c = f()
    except SynthError as exc:
        return (type(exc).__name__, str(exc))
    pred = None if c.predicted is None else (c.predicted.status, [s.modes for s in c.predicted.solutions])
    return (c.method, c.v_c.tolist(), c.v_t.tolist(), c.v_f.tolist(), c.desired_modes, repr(c.details),
            None if c.solver is None else c.solver.name, pred)


def _same_at_every_pose(path: Path, method: str, n: int) -> None:
    pr = load_problem(path)
    ctl = Controller(pr, method, robust=False) if method == "qp" else Controller(pr, method)
    for i, pose in enumerate(_poses(pr, n, 3)):
        pred = i % 10 == 0
        assert _outcome(lambda p=pose, d=pred: ctl.command(p, predict=d)) == _outcome(
            lambda p=pose, d=pred: ctl.command_at(ctl.state(p), predict=d)), (path.stem, pose)


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
@pytest.mark.parametrize("method", ["closed-form", "qp"])
def test_command_from_a_pose_is_bit_identical_to_the_command_at_its_state(path: Path, method: str) -> None:
    """On 3,000 poses (closed form; 400 for the QP) of every problem with one or two contacts, Controller.command
    (the plain-float path) gives the same command, bit for bit (v_c, v_t, v_f, modes, details, solver, prediction),
    or the same error, as command_at(state(pose)) (the ContactState path)."""
    _same_at_every_pose(path, method, 2400 if method == "closed-form" else 320)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
@pytest.mark.parametrize("method", ["closed-form", "qp"])
def test_command_from_a_pose_is_the_command_at_its_state_quick(path: Path, method: str) -> None:
    """The bit-for-bit test above on 50 poses per problem (the quick check's and the mutation tests' share)."""
    _same_at_every_pose(path, method, 40)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_closed_form_from_a_pose_meets_props_5_to_8_at_the_independent_geometry(path: Path) -> None:
    """At 200 poses the plain-float closed form's v_t is tangent to every contact's C-face (n'.v_t = 0 with n' from
    contact_geometry's numpy arrays) with |v_t| = speed, |v_f| = push, v_c = v_t + v_f, and each desired mode is the
    sign of the contact's sliding speed v_f.v_t."""
    pr = load_problem(path)
    ctl = Controller(pr)
    c = pr.command
    checked = 0
    for pose in _poses(pr, 160, 4):
        try:
            cmd = ctl.command(pose, predict=False)
        except SynthError:
            continue
        checked += 1
        gs = [contact_geometry(pr, s, pose) for s in pr.contacts]
        for g, mode in zip(gs, cmd.desired_modes, strict=True):
            assert abs(g.n_prime @ cmd.v_t) <= 1e-12 * c.speed * np.linalg.norm(g.n_prime)
            slip = g.v_f @ cmd.v_t
            if mode != "stick":
                assert math.copysign(1.0, slip) == (1.0 if mode == "slide+" else -1.0)
        assert np.linalg.norm(cmd.v_t) == pytest.approx(c.speed, rel=1e-12)
        assert np.linalg.norm(cmd.v_f) == pytest.approx(c.push, rel=1e-12)
        np.testing.assert_array_equal(cmd.v_c, cmd.v_t + cmd.v_f)
    assert checked >= 100


def test_controller_names_the_solver_that_produced_the_command() -> None:
    """The nominal QP's default solve is the certified KKT point (solver "kkt-point"); a backend asked for by name
    solves it itself, with the same command to 1e-9."""
    for path in (ROOT / "problems" / "peg-at-chamfer.toml", ROOT / "problems" / "peg-in-hole-two-contacts.toml"):
        pr = load_problem(path)
        auto = Controller(pr, "qp", robust=False).command(pr.start, predict=False)
        assert auto.solver is not None and auto.solver.name == NAME
        for name in ("daqp", "osqp"):
            got = Controller(pr, "qp", robust=False, solver=name).command(pr.start, predict=False)
            assert got.solver is not None and got.solver.name == name
            np.testing.assert_allclose(got.v_c, auto.v_c, rtol=0, atol=(1e-9 if name == "daqp" else 1e-5)
                                       * pr.command.speed)


# --- the KKT point against daqp on the same QP ---------------------------------------------------------------


def _tangent_motion(rng: np.random.Generator, st: ContactState) -> np.ndarray:
    """A random unit motion in every contact's tangent plane (``n'_k . v = 0``)."""
    N = np.array([g.n_prime for g in st.contacts])
    v = rng.normal(size=3)
    v -= N.T @ np.linalg.lstsq(N.T, v, rcond=None)[0]
    return v / np.linalg.norm(v)


def _daqp_y(st: ContactState, modes, vt, push: float, W_rows) -> np.ndarray:
    """The solution ``y = (v_o, lam)`` by daqp of the nominal QP (:func:`nominal_parts`) with these data."""
    import daqp

    pa = nominal_parts(st, modes, vt, push=push, force_weight=0.1, W_rows=W_rows)
    x, _, flag, _ = daqp.solve(pa.P, pa.q, pa.C, pa.bu, pa.bl, pa.sense)
    assert flag == 1
    return np.asarray(x)


@pytest.mark.slow
def test_kkt_point_is_daqps_solution_of_the_same_qp_on_random_states() -> None:
    """On 2,000 random one- and two-contact states (random SPD B, mu, modes consistent with a random tangent v_t, a
    sticking contact's v_t made exactly non-sliding), kkt_point's y = (v_o, lam) is daqp's solution of the nominal QP
    built by nominal_parts, to 1e-9; it is certified (not None) in at least 90 % of them, with residuals at rounding,
    and refused by the KKT check at a tolerance below rounding."""
    rng = np.random.default_rng(11)
    solved = total = rounded = 0
    for i in range(2000):
        k = 1 + i % 2
        st = random_state(rng, k)
        vt = _tangent_motion(rng, st)
        stick = rng.integers(0, 4) if k == 1 else rng.integers(0, 6)
        modes = []
        for j, g in enumerate(st.contacts):
            slip = float(g.v_f @ vt)
            modes.append("stick" if j == stick else ("slide+" if slip > 0 else "slide-"))
        if "stick" in modes and k == 1:
            vf = st.contacts[0].v_f
            vt = vt - (vf @ vt) / (vf @ vf) * vf
            npr = st.contacts[0].n_prime
            vt -= npr * (npr @ vt) / (npr @ npr)
        modes = tuple(modes)
        W_rows = st.W_rows
        gs = tuple(g.scalars for g in st.contacts)
        try:
            got = kkt_point(gs, modes, tuple(vt.tolist()), push=0.5, force_weight=0.1, beta=(1.0, 1.0),
                            W_rows=W_rows)
        except SynthError:
            continue  # ill-posed (a sliding contact not pressed): the QP is not posed
        total += 1
        if got is None:
            continue
        solved += 1
        y, WG, targets, info = got
        ref = _daqp_y(st, modes, tuple(vt.tolist()), 0.5, W_rows)
        np.testing.assert_allclose(y, ref, rtol=0, atol=1e-9 * max(1.0, float(np.max(np.abs(ref)))))
        assert info.name == NAME and info.status == "optimal"
        sc = max(1.0, float(np.max(np.abs(y))))
        assert max(info.primal_residual, info.dual_residual) <= 1e-12 * sc and abs(info.duality_gap) <= 1e-10 * sc**2
        np.testing.assert_allclose(y[3:], targets, rtol=0, atol=0)
        if max(info.primal_residual, info.dual_residual, abs(info.duality_gap)) > 0.0:
            rounded += 1  # the KKT check is applied: far below rounding (tol 1e-30) it refuses the point
            assert kkt_point(gs, modes, tuple(vt.tolist()), push=0.5, force_weight=0.1, beta=(1.0, 1.0),
                             W_rows=W_rows, tol=1e-30) is None
    assert total >= 1300 and solved >= 0.9 * total, (solved, total)
    assert rounded >= 100


def test_kkt_point_hands_a_qp_whose_sliding_constraint_is_active_to_the_solver() -> None:
    """A desired motion that slides the contact against its desired mode makes sigma v_f . v_o >= 0 active at the
    optimum: kkt_point returns None (daqp's optimum has that constraint at zero, not at v_o = v_t)."""
    rng = np.random.default_rng(2)
    for _ in range(50):
        st = random_state(rng, 1)
        g = st.contacts[0]
        vt = _tangent_motion(rng, st)
        mode = "slide-" if g.v_f @ vt > 0 else "slide+"  # the opposite sense
        try:
            got = kkt_point((g.scalars,), (mode,), tuple(vt.tolist()), push=0.5, force_weight=0.1, beta=(1.0, 1.0),
                            W_rows=st.W_rows)
        except SynthError:
            continue
        assert got is None
        y = _daqp_y(st, (mode,), tuple(vt.tolist()), 0.5, st.W_rows)
        assert abs(g.v_f @ y[:3]) <= 1e-9


@pytest.mark.parametrize("eps, solvable", [(1e-4, True), (1e-6, False)])
def test_gram_solve_refuses_nearly_dependent_rows(eps: float, solvable: bool) -> None:
    """Rows (1, 0, 0) and (1, eps, 0): the second squared pivot eps^2 against PIVOT_REL (1e-10) decides; a solved
    system gives E v_o = 0 for v_o = b - E^T z."""
    E = [(1.0, 0.0, 0.0), (1.0, eps, 0.0)]
    b = (0.3, -0.7, 0.2)
    z = _gram_solve(E, b)
    assert (z is not None) == solvable
    assert PIVOT_REL == 1e-10
    if z is not None:
        v = np.array(b) - np.array(E).T @ np.array(z)
        np.testing.assert_allclose(np.array(E) @ v, 0.0, atol=1e-9)
        np.testing.assert_allclose(v, (0.0, 0.0, 0.2), atol=1e-6)  # condition number ~1e8


def test_gram_solve_of_three_rows_projects_onto_their_null_space() -> None:
    """Three independent rows: v_o = b - E^T z is zero (their null space is {0}); four rows: None."""
    E = [(1.0, 0.2, 0.0), (0.0, 1.0, 0.5), (0.3, 0.0, 1.0)]
    b = (0.3, -0.7, 0.2)
    z = _gram_solve(E, b)
    assert z is not None
    np.testing.assert_allclose(np.array(b) - np.array(E).T @ np.array(z), 0.0, atol=1e-14)
    assert _gram_solve(E + [(1.0, 1.0, 1.0)], b) is None
    assert _gram_solve([(0.0, 0.0, 0.0)], b) is None


def test_nominal_qp_default_solve_equals_daqp_on_random_states() -> None:
    """synthesize_from_state with the default solve (the KKT point) and with solver="daqp" give the same command
    (v_c to 1e-9, same modes, same prediction status) on 400 random one- and two-contact states."""
    rng = np.random.default_rng(5)
    compared = 0
    for i in range(400):
        k = 1 + i % 2
        st = random_state(rng, k)
        p1 = st.pose.generalized(st.rho)
        p2 = p1 + 2.0 * _tangent_motion(rng, st)
        out = []
        for solver in (None, "daqp"):
            try:
                c = synthesize_from_state(st, p2, speed=1.0, push=0.5, solver=solver, maximize_margin=False)
            except SynthError as exc:
                out.append(type(exc).__name__)
                continue
            out.append(c)
        if isinstance(out[0], str) or isinstance(out[1], str):
            assert out[0] == out[1]
            continue
        compared += 1
        a, b = out
        np.testing.assert_allclose(a.v_c, b.v_c, rtol=0, atol=1e-9)
        assert a.desired_modes == b.desired_modes and a.predicted.status == b.predicted.status
    assert compared >= 300


def test_two_contact_fast_path_defers_an_ambiguous_outcome() -> None:
    """Where the two-contact nominal command's outcome is ambiguous (the wedging peg), the plain-float path returns
    None and the controller's command is the state path's (the margin QP, solved by daqp), not the ambiguous one."""
    pr = load_problem(ROOT / "problems" / "peg-in-hole-wedging-mu1.toml")
    ctl = Controller(pr, "qp", robust=False)
    p = pr.start
    gs = ctl.scalars(p)
    assert two_contact_command_scalars(gs, (p.x, p.y, pr.rho * p.phi), ctl._p2t, pr.command.beta, ctl._units,
                                       tol=ctl.tol) is None
    got = ctl.command(p, predict=True)
    assert _outcome(lambda: got) == _outcome(lambda: ctl.command_at(ctl.state(p), predict=True))
    assert got.solver is not None and got.solver.name != NAME and got.predicted.status != "ambiguous"


def test_never_pressed_is_the_pair_press_check() -> None:
    """On 3,000 random pairs (normals n', columns B^-1 d, entries of M = n'^T B^-1 d around zero and around the
    relative threshold) _never_pressed is true exactly when check_pair_presses refuses the pair."""
    rng = np.random.default_rng(4)

    class _G:
        def __init__(self, n: tuple[float, float, float]) -> None:
            self.scalars = type("S", (), {"n_prime": n})()

    for i in range(3000):
        n = [tuple(rng.normal(size=3).tolist()) for _ in range(2)]
        w = [tuple(rng.normal(size=3).tolist()) for _ in range(2)]
        if i % 3 == 0:  # make every M_ij small: w_j nearly orthogonal to both normals, plus a tiny part along them
            c = np.cross(n[0], n[1])
            w = [tuple((c * rng.normal() + rng.normal(size=3) * 10.0 ** rng.uniform(-16, -10)).tolist())
                 for _ in range(2)]
        try:
            check_pair_presses([_G(n[0]), _G(n[1])], [(1.0, 0.0, 0.0)] * 2, w)
            refused = False
        except SynthError:
            refused = True
        assert _never_pressed(n[0], n[1], w[0], w[1]) == refused


# --- the forward model from plain floats -------------------------------------------------------------------------


@pytest.mark.slow
def test_predict_floats_is_predict_fast_on_the_same_floats() -> None:
    """On 2,000 random one- and two-contact states and commands, predict_floats (damping rows, contact rows) gives
    predict_fast's prediction (status, modes, v_o, forces, exactly) and predict_status_floats its status, both None
    where predict_fast is; a contact row whose v_f is not (n'_y, -n'_x, .) is refused."""
    rng = np.random.default_rng(8)
    for i in range(2000):
        st = random_state(rng, 1 + i % 2)
        v = rng.normal(size=3)
        cs = [(g.nx, g.ny, g.nq / g.rho, g.ny, -g.nx, g.vq / g.rho, g.mu) for g in (c.scalars for c in st.contacts)]
        a = predict_fast(st, v)
        b = predict_floats(st.damping.tolist(), cs, v)
        status = predict_status_floats(st.damping.tolist(), cs, tuple(v.tolist()))
        assert (a is None) == (b is None) == (status is None)
        if a is None:
            continue
        assert status == a.status
        assert a.status == b.status and len(a.solutions) == len(b.solutions)
        for s, t in zip(a.solutions, b.solutions, strict=True):
            assert s.modes == t.modes
            for f in ("v_o", "lam_n", "lam_t", "reaction"):
                np.testing.assert_array_equal(getattr(s, f), getattr(t, f))
    st = random_state(rng, 2)
    cs = [(g.nx, g.ny, g.nq / g.rho, -g.ny, g.nx, g.vq / g.rho, g.mu) for g in (c.scalars for c in st.contacts)]
    assert predict_floats(st.damping.tolist(), cs, np.ones(3)) is None
    assert predict_status_floats(st.damping.tolist(), cs, np.ones(3)) is None


def test_predict_floats_takes_damping_rows_of_any_numbers_and_refuses_bad_ones() -> None:
    """Integer damping rows give the float rows' prediction; rows that are not 3x3 numbers, not symmetric or not
    positive definite are handed back (None)."""
    rng = np.random.default_rng(9)
    st = random_state(rng, 2)
    cs = [(g.nx, g.ny, g.nq / g.rho, g.ny, -g.nx, g.vq / g.rho, g.mu) for g in (c.scalars for c in st.contacts)]
    v = (0.3, -1.0, 0.2)
    a = predict_floats([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 1.0]], cs, v)
    b = predict_floats([[2, 0, 0], [0, 3, 0], [0, 0, 1]], cs, v)
    assert a is not None and b is not None and a.status == b.status
    np.testing.assert_array_equal(a.solutions[0].v_o, b.solutions[0].v_o)
    for bad in ([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]], [["a", 0, 0], [0, 1, 0], [0, 0, 1]]):
        assert predict_floats(bad, cs, v) is None
