"""The engine-neutral parts of synth.engines (no engine needed): the damping law in joint coordinates, the derived
settings, friction per piece pair, availability and the error for a missing engine."""

from __future__ import annotations

import importlib.util
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import synth
from synth import InputError, load_problem, make_problem
from synth.engines import EngineError, EngineUnavailable, available, require
from synth.engines.settings import CONTACT_TIME, MASS_TIME, TIMESTEP, derive_settings, time_scale
from synth.engines.world import joint_damping, problem_settings, world_of
from tests.strategies import SETTINGS

ROOT = Path(__file__).resolve().parent.parent
BOX = ROOT / "problems" / "box-on-table.toml"
PEG = ROOT / "problems" / "peg-in-hole-two-contacts.toml"


@st.composite
def spd_and_rho(draw: st.DrawFn) -> tuple[np.ndarray, float]:
    """A random symmetric positive definite 3 x 3 matrix (condition number below 1e3) and a rho."""
    a = np.array(draw(st.lists(st.floats(-1, 1), min_size=9, max_size=9))).reshape(3, 3)
    q, _ = np.linalg.qr(a + 3 * np.eye(3))
    lam = np.array(draw(st.lists(st.floats(1e-3, 1.0), min_size=3, max_size=3)))
    rho = draw(st.floats(0.05, 20.0))
    return q @ np.diag(lam) @ q.T, rho


@settings(**SETTINGS)
@given(spd_and_rho(), st.lists(st.floats(-2, 2), min_size=6, max_size=6))
def test_joint_damping_gives_the_same_force_and_power(Brho: tuple[np.ndarray, float], vs: list[float]) -> None:
    """The joint force S B S (theta_dot_c - theta_dot) is the image S f of f = B (v_c - v), with the same power."""
    B, rho = Brho
    v_c, v = np.array(vs[:3]), np.array(vs[3:])
    S = np.diag([1.0, 1.0, rho])
    th_c, th = v_c / np.diag(S), v / np.diag(S)          # joint rates (x, y, omega): v = S theta_dot
    f = B @ (v_c - v)                                    # generalized force (F_x, F_y, tau / rho)
    tau = joint_damping(B, rho) @ (th_c - th)            # joint force (F_x, F_y, tau)
    assert np.allclose(tau, [f[0], f[1], rho * f[2]], rtol=1e-12, atol=1e-12)
    assert math.isclose(float(tau @ th), float(f @ v), rel_tol=1e-9, abs_tol=1e-12)


def test_the_dampers_sum_to_the_joint_damping() -> None:
    """The three tendon dampers lambda_j e_j e_j^T (orthonormal e_j, lambda_j > 0) add up to K = S B S."""
    w = world_of(load_problem(ROOT / "problems" / "box-tipping-over-table-edge.toml"))
    E, lam = w.damper_axes, w.damper_gains
    assert np.all(lam > 0)
    assert np.allclose(E @ E.T, np.eye(3), atol=1e-12)
    assert np.allclose(sum(lam[j] * np.outer(E[j], E[j]) for j in range(3)), w.joint_damping, atol=1e-12)


def test_time_scale_is_the_motion_time_or_the_size_time() -> None:
    """T = min(distance / speed, size / max(speed, push))."""
    assert time_scale(1.0, 1.0, 0.5, 10.0) == 1.0              # the motion is quicker
    assert time_scale(8.0, 0.1, 1.0, 1.2) == pytest.approx(1.2)  # slow and long: the size at the push rate
    assert time_scale(0.0, 1.0, 1.0, 2.0) == 2.0                # no motion: the size time


def test_settings_follow_from_the_time_scale() -> None:
    """The velocity transient m / lambda_min(B), the contact time constant and the time step are fractions of T."""
    B = np.diag([2.0, 0.5, 1.0])
    s = derive_settings(B, 3.0, 0.8)
    assert s.mass / 0.5 == pytest.approx(MASS_TIME * 0.8)
    assert s.contact_time == pytest.approx(CONTACT_TIME * 0.8)
    assert s.timestep == pytest.approx(TIMESTEP * 0.8)
    assert s.contact_time / s.timestep == pytest.approx(10.0)
    p = load_problem(BOX)
    assert problem_settings(p).time_scale == pytest.approx(min(1.0, p.size / 1.0))
    with pytest.raises(InputError, match="time scale"):
        derive_settings(B, 1.0, 0.0)


def test_friction_goes_to_the_pairs_of_the_listed_contacts() -> None:
    """The peg's contacts (mu 0.2 on the left wall, 0.35 on the right rim) set the friction of the pairs holding
    their features; the other pairs get the default mu."""
    p = load_problem(PEG)
    w = world_of(p)
    assert len(w.mobile_pieces) == 1 and len(w.fixed_pieces) == 3
    listed = {k: v for k, v in w.friction.items() if v != p.mu}
    assert sorted(listed.values()) == [0.35]
    (i, j), = listed
    assert np.any(np.all(np.isclose(w.fixed_pieces[j][1], [0.55, 0.0]), axis=1))   # the piece with the rim vertex
    assert len(w.friction) == 3


def test_two_frictions_on_one_pair_cannot_be_represented() -> None:
    """Both corners of the box on the table are on one pair (mobile box, table): different mu is an EngineError."""
    with open(BOX, "rb") as fh:
        data = tomllib.load(fh)
    data["contacts"][1]["mu"] = 0.5
    with pytest.raises(EngineError, match="same pair of convex pieces"):
        world_of(make_problem(data))


def test_a_missing_engine_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the engine's package: EngineUnavailable naming the pip install; the CLI prints it and exits 1."""
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco" else real(name, *a))
    assert not available("mujoco")
    with pytest.raises(EngineUnavailable, match=r"pip install 'synth\[mujoco\]'"):
        require("mujoco")
    from synth.cli import main

    assert main(["crosscheck", str(BOX), "--engine", "mujoco"]) == 1


def test_the_report_without_mujoco_runs_no_engine_and_refuses_one_asked_for(monkeypatch: pytest.MonkeyPatch,
                                                                           capsys: pytest.CaptureFixture[str],
                                                                           tmp_path: Path) -> None:
    """Without MuJoCo, `synth compare`'s default (auto) runs no engine; `--engine mujoco` exits 1 naming the pip
    install, before any analysis."""
    from synth.cli import main
    from synth.report.engine import resolve_engine

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco" else real(name, *a))
    assert resolve_engine("auto") is None and resolve_engine("none") is None
    capsys.readouterr()
    assert main(["compare", str(BOX), "--out", str(tmp_path / "r"), "--engine", "mujoco"]) == 1
    assert "pip install 'synth[mujoco]'" in capsys.readouterr().err and not (tmp_path / "r").exists()


def test_an_unknown_engine_is_bad_input() -> None:
    """An engine name that is not one of synth's is an InputError listing the valid ones."""
    with pytest.raises(InputError, match="engine = 'bullet'; valid: 'mujoco', 'drake'"):
        require("bullet")
    assert not available("bullet")


def test_the_sweep_refuses_an_unknown_plant() -> None:
    """engine_plant accepts rigid, mujoco and drake; sweep(plant=...) refuses a plain name."""
    from synth.analysis.sweep import sweep
    from synth.engines.sweep import engine_plant

    with pytest.raises(InputError, match="plant = 'bullet'; valid: 'rigid', 'mujoco', 'drake'"):
        engine_plant("bullet")
    with pytest.raises(InputError, match=r"plant = 'mujoco'; valid: None .*engine_plant\('mujoco'\)"):
        sweep(load_problem(BOX), 1, plant="mujoco")  # type: ignore[arg-type]


def test_crosscheck_is_public() -> None:
    """synth.crosscheck is in the public API."""
    assert "crosscheck" in synth.__all__ and callable(synth.crosscheck)
