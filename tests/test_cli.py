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
    keys = {"type", "gap", "n", "r", "n_prime", "n_hat", "t_r", "t_p", "t_s", "t_q", "friction_vector", "e_plus",
            "e_minus"}
    assert keys <= set(d["contacts"][0])
    pr = load_problem(BOX)
    assert d["rho"] == pytest.approx(pr.rho)
    for c, g in zip(d["contacts"], contact_geometries(pr), strict=True):
        assert np.allclose(c["t_r"], g.t_r) and np.allclose(c["e_minus"], g.e_minus)
        assert np.isclose(np.linalg.norm(c["t_p"]), 1.0) and np.isclose(np.linalg.norm(c["e_plus"]), 1.0)
    assert np.isclose(np.linalg.norm(d["c_edge_tangent"]), 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["qp", "closed-form"])
def test_command_json_has_the_documented_keys(method):
    """`synth command --json` gives method, v_c, v_t, v_f, predicted, margins, solver; v_c = v_t + v_f."""
    d = json.loads(run("command", CHAMFER, "--method", method, "--json").stdout)
    assert {"method", "v_c", "v_t", "v_f", "predicted", "margins", "solver"} <= set(d)
    assert np.allclose(np.add(d["v_t"], d["v_f"]), d["v_c"])
    assert d["predicted"]["status"] in ("unique", "ambiguous", "none")
    assert {"v_o", "modes", "lam_n", "lam_t", "reaction"} <= set(d["predicted"]["solutions"][0])
    assert (d["solver"] is None) == (method == "closed-form")


@pytest.mark.slow
def test_command_nominal_and_solver_flags():
    """`--nominal` ignores [uncertainty] and `--solver osqp` selects the backend."""
    robust = json.loads(run("command", CHAMFER, "--json").stdout)
    nominal = json.loads(run("command", CHAMFER, "--nominal", "--solver", "osqp", "--json").stdout)
    cf = json.loads(run("command", CHAMFER, "--method", "closed-form", "--json").stdout)
    assert nominal["solver"]["name"] == "osqp"
    assert np.allclose(nominal["v_c"], cf["v_c"], atol=1e-6)
    assert not np.allclose(robust["v_c"], cf["v_c"], atol=1e-6)


@pytest.mark.slow
def test_margins_side_by_side():
    """`synth margins --json` compares the closed-form, tracking-QP and max-margin commands, each with the
    guaranteed margins and the certified scale."""
    doc = json.loads(run("margins", CHAMFER, "--json").stdout)
    assert doc["schema"] == "margins"
    d = doc["methods"]
    assert set(d) == {"closed-form", "qp", "max-margin"}
    assert d["qp"]["margins"]["holds"] is True
    for name in d:
        m = d[name]["margins"]
        assert {"mu_interval", "normal_angle_rad", "position", "certified_scale", "mu_interval_exists"} <= set(m)
    assert d["max-margin"]["margins"]["certified_scale"] >= d["closed-form"]["margins"]["certified_scale"]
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


WEDGE = str(ROOT / "problems" / "peg-in-hole-wedging-mu1.toml")


@pytest.mark.slow
def test_exit_status_says_whether_the_outcome_is_guaranteed():
    """Exit 0 only when the predicted outcome is unique and in the desired modes; 3 when a command was computed
    but its outcome is not guaranteed (issue 10, finding 5: `synth command` used to exit 0 with unique: false)."""
    amb = run("command", WEDGE, "--method", "closed-form", "--json", ok=False)
    d = json.loads(amb.stdout)
    assert amb.returncode == 3 and d["predicted"]["status"] == "ambiguous" and d["guaranteed"] is False
    assert "NOT GUARANTEED" in run("command", WEDGE, "--method", "closed-form", ok=False).stdout
    good = run("command", WEDGE, "--json")
    assert json.loads(good.stdout)["guaranteed"] is True and json.loads(good.stdout)["predicted"]["status"] == "unique"
    assert run("margins", WEDGE, ok=False).returncode == 3  # the closed form is not guaranteed there
    assert run("margins", BOX).returncode == 0
    # predict: 0 for a unique outcome, 3 otherwise (pulling straight up separates, uniquely)
    assert run("predict", BOX, "--velocity=0,1,0").returncode == 0
    wedge_cf = json.loads(amb.stdout)["v_c"]
    p = run("predict", WEDGE, "--velocity=" + ",".join(repr(x) for x in wedge_cf), ok=False)
    assert p.returncode == 3 and "ambiguous" in p.stdout
    assert run("command", WEDGE, "--method", "nonsense", ok=False).returncode == 2


def test_help_documents_the_exit_statuses():
    """`synth --help` lists what each exit status means."""
    out = run("--help").stdout
    for code in ("0", "1", "2", "3"):
        assert f"\n  {code}  " in out


@pytest.mark.slow
def test_command_json_carries_the_margins_object_of_synth_margins():
    """`synth command --json` has the same margins object (same keys, same values) as `synth margins --json`."""
    c = json.loads(run("command", CHAMFER, "--json").stdout)
    m = json.loads(run("margins", CHAMFER, "--json").stdout)["methods"]["qp"]
    assert c["margins"] == m["margins"] and c["v_c"] == m["v_c"]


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
