"""synth's performance benchmark: one command, one table.

Run ``python benchmarks/run.py`` (add ``--quick`` for fewer repetitions). Every row is timed in
this run with ``time.perf_counter_ns``: median and 90th percentile of single calls [us], and the
ratio to the row's baseline, measured side by side (the baseline is named in the row). The
cvxpy row needs ``pip install cvxpy`` (a benchmark-only dependency) and is skipped without it.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from synth import Uncertainty, load_problem  # noqa: E402
from synth.analysis.simulation import simulate
from synth.certify.scenarios import Scenario, perturb_state
from synth.commands.closed_form import closed_form_from_state
from synth.commands.qp.backends import solve_qp
from synth.commands.qp.batch import ContactArrays, synthesize_many
from synth.commands.qp.build import build_command_qp, force_targets
from synth.commands.qp.tracking import synthesize_from_state
from synth.forward import predict  # noqa: E402
from synth.geometry.desired import desired_modes, desired_velocity
from synth.geometry.state import contact_state


def timeit(f: Callable[[], object], n: int) -> tuple[float, float]:
    """Median and p90 of ``n`` calls [us], after a warm-up call."""
    f()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        f()
        ts.append((time.perf_counter_ns() - t0) / 1e3)
    ts.sort()
    return statistics.median(ts), ts[int(0.9 * (len(ts) - 1))]


def fresh(state):  # noqa: ANN001, ANN201
    """A copy of ``state`` with new contact objects (no cached per-state data), as after a move."""
    return replace(state, contacts=tuple(replace(g) for g in state.contacts))


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    n = 300 if ap.parse_args().quick else 3000
    rows: list[tuple[str, float, float, str, float]] = []

    def row(name: str, med: float, p90: float, base: str = "", base_med: float = float("nan")) -> None:
        rows.append((name, med, p90, base, med / base_med if base_med == base_med else float("nan")))

    one = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    two = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    s1, s2 = contact_state(one), contact_state(two)
    c1, c2 = one.command, two.command

    g1 = one.p2
    cf1 = timeit(lambda: closed_form_from_state(s1, g1, c1.speed, c1.push, predict=False), n)
    row("closed form, 1 contact (prepared state)", *cf1)
    qp1 = timeit(lambda: synthesize_from_state(s1, g1, speed=c1.speed, push=c1.push, predict=False), n)
    row("QP nominal, 1 contact", *qp1, "closed form, 1 contact", cf1[0])

    # two contacts, 4 scenarios: nominal + 3 perturbed states, QP built and solved
    v_t = desired_velocity(s2.contacts, two.p1, two.p2, c2.speed)
    modes = desired_modes(s2.contacts, v_t)
    scen = [Scenario(0.15, (0.005, -0.005), (0.001, 0.0)), Scenario(0.4, (-0.005, 0.005), (0.0, -0.001)),
            Scenario(0.3, (0.005, 0.005), (-0.001, 0.001))]
    states = [s2] + [perturb_state(s2, sc) for sc in scen]
    tg = force_targets(s2, modes, c2.push, c2.beta)
    f_min = 0.2 * tg

    def qp4() -> object:
        return solve_qp(build_command_qp(states, modes, v_t, tg, push=c2.push, f_min=f_min))

    row("QP, 2 contacts, 4 scenarios (build + solve)", *timeit(qp4, n))

    # the whole robust synthesis a user gets from synthesize(): 1 + 4 vertex scenarios (normal angles), the
    # margin-maximizing QP pair with the push budget, and a forward-model uniqueness check per scenario
    u4 = Uncertainty(None, 0.01, 0.0)

    def robust2() -> object:
        return synthesize_from_state(s2, two.p2, speed=c2.speed, push=c2.push, beta=c2.beta, uncertainty=u4,
                                     predict=False)

    row("synthesize, 2 contacts, 1 + 4 scenarios (margins, uniqueness)", *timeit(robust2, max(30, n // 10)))
    row("synthesize, 2 contacts, nominal (with the ambiguity check)",
        *timeit(lambda: synthesize_from_state(s2, two.p2, speed=c2.speed, push=c2.push, beta=c2.beta,
                                              predict=False), n // 3))

    ref2 = timeit(lambda: predict(fresh(s2), np.array([0.1, -1.0, 0.0]), method="reference"), n // 3)
    row("forward model, 2 contacts, new state: reference", *ref2)
    row("forward model, 2 contacts, new state", *timeit(lambda: predict(fresh(s2), np.array([0.1, -1.0, 0.0])), n),
        "reference path", ref2[0])
    ref1 = timeit(lambda: predict(fresh(s1), np.array([0.5, -1.0, 0.0]), method="reference"), n // 3)
    row("forward model, 1 contact, new state", *timeit(lambda: predict(fresh(s1), np.array([0.5, -1.0, 0.0])), n),
        "reference path", ref1[0])

    for name, pr, method in (("1 contact", one, "closed-form"), ("2 contacts", two, "closed-form"),
                             ("1 contact", one, "qp"), ("2 contacts", two, "qp")):
        ts = []
        for _ in range(5 if n < 1000 else 20):
            t0 = time.perf_counter_ns()
            res = simulate(pr, method)
            ts.append((time.perf_counter_ns() - t0) / 1e3 / max(1, len(res.steps)))
        ts.sort()
        label = "closed form" if method == "closed-form" else "QP"
        row(f"closed-loop step ({name}, {label}; {len(res.steps)} steps)", statistics.median(ts),
            ts[int(0.9 * (len(ts) - 1))])

    N = 200_000
    rng = np.random.default_rng(0)
    ang = rng.uniform(-np.pi, np.pi, N)
    ca = ContactArrays(np.column_stack((np.cos(ang), np.sin(ang))), rng.normal(size=(N, 2)), np.full(N, 0.5),
                       np.full(N, 0.3), rng.normal(size=(N, 3)))
    p2 = ca.p1 + rng.normal(size=(N, 3))
    tb = timeit(lambda: synthesize_many(ca, p2, speed=1.0, push=0.5, damping=np.diag([1.0, 2.0, 0.5])), 5)
    row(f"batch synthesize_many, per command ({1e6 / (tb[0] / N):,.0f} commands/s)", tb[0] / N, tb[1] / N,
        "QP nominal, 1 contact", qp1[0])

    ts = []
    for _ in range(5):
        t0 = time.perf_counter_ns()
        subprocess.run([sys.executable, "-m", "synth", "--help"], capture_output=True, check=True)
        ts.append((time.perf_counter_ns() - t0) / 1e3)
    ts.sort()
    row("start-up: python -m synth --help", statistics.median(ts), ts[-1])

    try:
        import cvxpy as cp
    except ImportError:
        cp = None
    if cp is not None:
        qp = build_command_qp([s1], desired_modes(s1.contacts, desired_velocity(s1.contacts, one.p1, one.p2, 1.0)),
                              desired_velocity(s1.contacts, one.p1, one.p2, c1.speed),
                              force_targets(s1, ("slide+",), c1.push, (1.0,)), push=c1.push)

        def with_cvxpy() -> np.ndarray:
            x = cp.Variable(qp.n)
            prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(qp.P)) + qp.q @ x),
                              [qp.G @ x <= qp.h, qp.A @ x == qp.b])
            prob.solve()
            return np.asarray(x.value)

        xs = with_cvxpy()
        xq, _ = solve_qp(qp)
        assert xq is not None and np.allclose(xs[:3], xq[:3], atol=1e-4), (xs, xq)
        tc = timeit(with_cvxpy, max(20, n // 30))
        row("the same nominal QP posed and solved in cvxpy", *tc)
        rows.append(("synth QP nominal, 1 contact, vs cvxpy (speed-up)", qp1[0], qp1[1], "cvxpy", tc[0] / qp1[0]))

    print(f"{'operation':62s} {'median us':>11s} {'p90 us':>11s}  {'ratio':>8s}  baseline")
    for name, med, p90, base, ratio in rows:
        r = f"{ratio:8.2f}" if ratio == ratio else " " * 8
        print(f"{name:62s} {med:11.2f} {p90:11.2f}  {r}  {base}")


if __name__ == "__main__":
    main()
