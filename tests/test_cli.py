"""The command line: JSON documents carry the documented keys; --help and --version work; no tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from synth import contact_geometries, load_problem

ROOT = Path(__file__).resolve().parents[1]
BOX = str(ROOT / "problems" / "box-on-table.toml")
CHAMFER = str(ROOT / "problems" / "peg-at-chamfer.toml")


def run(*args: str, ok: bool = True) -> subprocess.CompletedProcess[str]:
    p = subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True)
    assert "Traceback" not in p.stderr, p.stderr
    if ok:
        assert p.returncode == 0, p.stderr
    return p


def test_geometry_json_has_the_documented_keys_and_values():
    """`synth geometry --json` gives rho and, per contact, the frame vectors equal to the library's."""
    d = json.loads(run("geometry", BOX, "--json").stdout)
    keys = {"type", "gap", "n", "r", "n_prime", "n_hat", "t_r", "t_p", "t_s", "t_q", "v_f", "e_plus", "e_minus"}
    assert keys <= set(d["contacts"][0])
    pr = load_problem(BOX)
    assert d["rho"] == pytest.approx(pr.rho)
    for c, g in zip(d["contacts"], contact_geometries(pr), strict=True):
        assert np.allclose(c["t_r"], g.t_r) and np.allclose(c["e_minus"], g.e_minus)
        assert np.isclose(np.linalg.norm(c["t_p"]), 1.0) and np.isclose(np.linalg.norm(c["e_plus"]), 1.0)
    assert np.isclose(np.linalg.norm(d["c_edge_tangent"]), 1.0)


@pytest.mark.parametrize("method", ["qp", "closed-form"])
def test_command_json_has_the_documented_keys(method):
    """`synth command --json` gives method, v_c, v_t, v_f, predicted, margins, solver; v_c = v_t + v_f."""
    d = json.loads(run("command", CHAMFER, "--method", method, "--json").stdout)
    assert {"method", "v_c", "v_t", "v_f", "predicted", "margins", "solver"} <= set(d)
    assert np.allclose(np.add(d["v_t"], d["v_f"]), d["v_c"])
    assert d["predicted"]["status"] in ("unique", "ambiguous", "none")
    assert {"v_o", "modes", "lam_n", "lam_t", "reaction"} <= set(d["predicted"]["solutions"][0])
    assert (d["solver"] is None) == (method == "closed-form")


def test_command_nominal_and_solver_flags():
    """`--nominal` ignores [uncertainty] and `--solver osqp` selects the backend."""
    robust = json.loads(run("command", CHAMFER, "--json").stdout)
    nominal = json.loads(run("command", CHAMFER, "--nominal", "--solver", "osqp", "--json").stdout)
    cf = json.loads(run("command", CHAMFER, "--method", "closed-form", "--json").stdout)
    assert nominal["solver"]["name"] == "osqp"
    assert np.allclose(nominal["v_c"], cf["v_c"], atol=1e-6)
    assert not np.allclose(robust["v_c"], cf["v_c"], atol=1e-6)


def test_margins_side_by_side():
    """`synth margins --json` compares the closed-form and QP commands."""
    d = json.loads(run("margins", CHAMFER, "--json").stdout)
    assert set(d) == {"closed-form", "qp"}
    assert d["qp"]["margins"]["holds"] is True
    text = run("margins", CHAMFER).stdout
    assert "closed-form" in text and "mu_interval" in text


def test_help_and_version():
    """Every subcommand has --help; --version prints the version."""
    assert "synth" in run("--version").stdout
    for sub in ("check", "geometry", "predict", "command", "margins", "simulate"):
        assert "usage" in run(sub, "--help").stdout


def test_unknown_solver_is_reported_without_traceback():
    """A bad --solver exits non-zero with a message naming the installed backends."""
    p = run("command", BOX, "--solver", "nope", ok=False)
    assert p.returncode != 0 and "installed QP backends" in p.stderr


def test_missing_file_is_reported_without_traceback():
    """A missing problem file exits non-zero with 'file not found'."""
    p = run("command", "nope.toml", ok=False)
    assert p.returncode != 0 and "file not found" in p.stderr


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "localhost:8786", "tls://sched.example.org:8786",
                                     "[::1]:8786", "tcp://[::1]:8786", "scheduler", "ucx://10.0.0.2:13337"])
def test_scheduler_addresses_of_every_form_are_accepted(address: str) -> None:
    """`--scheduler` accepts Dask addresses with or without a protocol and a port, IPv4, IPv6 and host names."""
    from synth.cli import build_parser

    args = build_parser().parse_args(["sweep", BOX, "--scheduler", address])
    assert args.scheduler == address


def test_methods_are_checked_and_normalized() -> None:
    """`--methods` keeps the order given, without spaces; the default runs both methods."""
    from synth.cli import build_parser

    p = build_parser()
    assert p.parse_args(["sweep", BOX, "--methods", "qp, closed-form"]).methods == "qp,closed-form"
    assert p.parse_args(["sweep", BOX]).methods == "closed-form,qp"


def test_negative_numbers_parse_as_values_of_every_vector_option() -> None:
    """`--velocity -1,0,0` and `--start-error` values starting with '-' are values, not option names, so the types
    check them (`--start-error -1,0,0` is then refused for the negative bound, not as an unknown option)."""
    from synth.cli import build_parser

    p = build_parser()
    assert np.array_equal(p.parse_args(["predict", BOX, "--velocity", "-1,0,-0.5"]).velocity, [-1.0, 0.0, -0.5])
    assert p.parse_args(["simulate", BOX, "--velocity", "-1e-3,2,0"]).velocity == "-1e-3,2,0"
    with pytest.raises(SystemExit) as info:
        p.parse_args(["sweep", BOX, "--start-error", "-1,0,0"])
    assert info.value.code == 2
