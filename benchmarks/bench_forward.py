"""Timing of the forward model :func:`synth.forward.predict` with one and two contacts.

Run ``python benchmarks/bench_forward.py [--calls N]``. Two tables:

1. **New state per call, fast path vs reference** (the simulation case: the configuration, hence
   the contact state, changes at every step). Each call gets a fresh
   :class:`~synth.geometry.state.ContactState`; ``predict(..., method="auto")`` (the plain-float fast path
   of :mod:`synth.forward.fast` for ``K <= 2``, with its fallback to the reference) and
   ``predict(..., method="reference")`` (validation and the per-state preparation of the ``4**K``
   mode systems of :class:`~synth.forward.ForwardModel` included) are timed in alternating blocks
   of 50 calls, so that both see the same machine load. The fallback column counts the calls the
   fast path handed to the reference (degenerate or borderline cases, here the box pushed exactly
   along the edge of its face contact's friction cone, one command in five).
2. **Reference, prepared model**: repeated ``predict(..., method="reference")`` on one state (its
   prepared model is reused) and ``ForwardModel.predict`` on a model prepared once.

Each row gives the median and the 90th percentile over ``N`` calls (``time.perf_counter_ns``; the
states are built outside the timed region), with commands cycling through sliding, sticking
(statically indeterminate for the box's face contact), separating and jamming cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from synth import make_problem
from synth.forward import predict
from synth.forward.fast import fallback_reason
from synth.forward.reference import ForwardModel
from synth.geometry.state import ContactState, contact_state
from synth.io.problem_file import load_problem

ROOT = Path(__file__).resolve().parent.parent


def _one_contact() -> ContactState:
    """A box corner on a table (the box tilted by 0.3 rad), mu = 0.5."""
    a, c, phi = 0.5, 0.25, 0.3
    corner = np.array([-a, -c])
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    y = -float((R @ corner)[1])
    p = make_problem({"mu": 0.5, "mobile": {"vertices": [[-a, -c], [a, -c], [a, c], [-a, c]]},
                      "fixed": [{"vertices": [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]}],
                      "start": {"x": 0.0, "y": y, "phi": phi}, "goal": {"x": 1.0, "y": y, "phi": phi},
                      "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})
    return contact_state(p)


def _two_contacts() -> ContactState:
    """The box on the table of ``problems/box-on-table.toml`` (two type-B contacts)."""
    return contact_state(load_problem(ROOT / "problems" / "box-on-table.toml"))


def _wedge() -> ContactState:
    """A 2 x 1 block tilted by 0.2 rad between two vertical walls (wedging), mu = 0.5."""
    a, c, phi = 1.0, 0.5, 0.2
    xr = a * math.cos(phi) + c * math.sin(phi)
    p = make_problem({"mu": 0.5, "mobile": {"vertices": [[-a, -c], [a, -c], [a, c], [-a, c]]},
                      "fixed": [{"vertices": [[-5, -5], [-xr, -5], [-xr, 5], [-5, 5]]},
                                {"vertices": [[xr, -5], [5, -5], [5, 5], [xr, 5]]}],
                      "start": {"x": 0, "y": 0, "phi": phi}, "goal": {"x": 0, "y": -1, "phi": phi},
                      "contacts": [{"type": "B", "mobile_vertex": 3, "fixed": 0, "fixed_edge": 1},
                                   {"type": "B", "mobile_vertex": 1, "fixed": 1, "fixed_edge": 3}]})
    return contact_state(p)


COMMANDS = [np.array(v, dtype=float) for v in
            ([1.0, -0.5, 0.0], [0.1, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, -0.4, 0.2], [0.3, -1.0, 0.5])]

CASES: tuple[tuple[str, Callable[[], ContactState]], ...] = (
    ("1 contact (corner)", _one_contact), ("2 contacts (box on table)", _two_contacts),
    ("2 contacts (wedge)", _wedge))


def _stats(ts: list[int]) -> tuple[float, float]:
    """Median and 90th percentile [us] of times in ns."""
    ts = sorted(ts)
    return statistics.median(ts) / 1e3, ts[int(0.9 * (len(ts) - 1))] / 1e3


def _time(fn: Callable[[int], object], calls: int) -> tuple[float, float]:
    """Median and 90th percentile of ``fn(i)`` over ``calls`` calls [us]."""
    for i in range(min(50, calls)):  # warm-up
        fn(i)
    ts = []
    for i in range(calls):
        t0 = time.perf_counter_ns()
        fn(i)
        ts.append(time.perf_counter_ns() - t0)
    return _stats(ts)


def _new_state_rows(calls: int, block: int = 50) -> list[tuple[str, float, float, float, float, int]]:
    """Per case: fast median, p90, reference median, p90 [us], number of fallbacks.

    The two paths run in alternating blocks of ``block`` calls, so that both see the same machine
    load, each call on a state object it has not seen.
    """
    rows = []
    for name, make in CASES:
        st = make()
        fall = sum(fallback_reason(st, COMMANDS[i % 5]) is not None for i in range(calls))
        states = {m: [dataclasses.replace(st) for _ in range(calls + 50)] for m in ("auto", "reference")}
        for m in ("auto", "reference"):  # warm-up
            for i in range(50):
                predict(states[m][i], COMMANDS[i % 5], method=m)
        ts: dict[str, list[int]] = {"auto": [], "reference": []}
        for start in range(50, calls + 50, block):
            for m in ("auto", "reference"):
                out, sts = ts[m], states[m]
                for i in range(start, min(start + block, calls + 50)):
                    v, a = COMMANDS[i % 5], sts[i]
                    t0 = time.perf_counter_ns()
                    predict(a, v, method=m)
                    out.append(time.perf_counter_ns() - t0)
        rows.append((name, *_stats(ts["auto"]), *_stats(ts["reference"]), fall))
    return rows


def main() -> None:
    """Print the timing tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000, help="calls per row (default 5000)")
    args = ap.parse_args()
    n = args.calls
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"forward model timing, {n} calls per row (commands cycle through 5 cases); "
          f"{os.cpu_count()} CPUs, load average {load:.2f}")
    print()
    print("new contact state per call: predict(method='auto') vs predict(method='reference')")
    rows = _new_state_rows(n)
    w = max(len(r[0]) for r in rows)
    print(f"{'case':<{w}}  {'fast median':>11} {'fast p90':>9}  {'ref median':>10} {'ref p90':>8}  "
          f"{'ratio':>6}  {'fallbacks':>9}   [us]")
    for name, fm, f9, rm, r9, fall in rows:
        print(f"{name:<{w}}  {fm:11.1f} {f9:9.1f}  {rm:10.1f} {r9:8.1f}  {rm / fm:6.1f}  {fall:9d}")
    print()
    print("reference, prepared model reused")
    rrows = []
    for name, make in CASES:
        st = make()
        model = ForwardModel(st)

        def same_state(i: int, s: ContactState = st) -> object:
            return predict(s, COMMANDS[i % 5], method="reference")

        def prepared(i: int, m: ForwardModel = model) -> object:
            return m.predict(COMMANDS[i % 5])

        rrows.append((name, "predict (same state)", *_time(same_state, n)))
        rrows.append((name, "ForwardModel.predict", *_time(prepared, n)))
    print(f"{'case':<{w}}  {'call':<22} {'median [us]':>12} {'p90 [us]':>10}")
    for name, how, med, p90 in rrows:
        print(f"{name:<{w}}  {how:<22} {med:12.1f} {p90:10.1f}")


if __name__ == "__main__":
    main()
