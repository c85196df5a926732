"""Timing of the commands: closed form, QP (nominal and robust), margins, and closed-loop steps.

Run ``python benchmarks/bench_commands.py [--calls N]``. Each row: median and 90th percentile
over ``N`` calls (``time.perf_counter_ns``), from a prepared contact state.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from synth import load_problem
from synth.closed_form import closed_form_from_state
from synth.simulation import simulate
from synth.state import contact_state
from synth.synthesis import synthesize_from_state

ROOT = Path(__file__).resolve().parent.parent


def timeit(f: Callable[[], object], n: int) -> tuple[float, float]:
    """Median and p90 of ``n`` calls [us]."""
    f()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        f()
        ts.append((time.perf_counter_ns() - t0) / 1e3)
    ts.sort()
    return statistics.median(ts), ts[int(0.9 * (len(ts) - 1))]


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=500)
    n = ap.parse_args().calls
    one = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    two = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    rows = []
    for name, pr in (("1 contact", one), ("2 contacts", two)):
        st = contact_state(pr)
        c = pr.command
        rows.append((f"closed form, {name}", *timeit(
            lambda st=st, pr=pr, c=c: closed_form_from_state(st, pr.p2, c.speed, c.push, c.beta, predict=False), n)))
        rows.append((f"QP nominal, {name}", *timeit(
            lambda st=st, pr=pr, c=c: synthesize_from_state(st, pr.p2, speed=c.speed, push=c.push, beta=c.beta,
                                                            predict=False), n)))
        rows.append((f"QP robust ({pr.uncertainty is not None and 'uncertainty' or '-'}), {name}", *timeit(
            lambda st=st, pr=pr, c=c: synthesize_from_state(st, pr.p2, speed=c.speed, push=c.push, beta=c.beta,
                                                            uncertainty=pr.uncertainty, predict=False),
            max(5, n // 20))))
    for name, pr in (("1 contact", one), ("2 contacts", two)):
        for method in ("closed-form", "qp"):
            t0 = time.perf_counter()
            res = simulate(pr, method)
            dt = time.perf_counter() - t0
            rows.append((f"simulate {method}, {name}: {len(res.steps)} steps, {len(res.steps) / dt:.0f} steps/s",
                         1e6 * dt / max(1, len(res.steps)), float("nan")))
    print(f"{'operation':70s} {'median us':>10s} {'p90 us':>10s}")
    for r in rows:
        print(f"{r[0]:70s} {r[1]:10.1f} {r[2]:10.1f}")


if __name__ == "__main__":
    main()
