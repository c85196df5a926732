"""Timing of the forward model :func:`synth.forward.predict` with one and two contacts.

Run ``python benchmarks/bench_forward.py [--calls N]``. Three ways of calling are timed:

* ``predict (same state)``: repeated :func:`~synth.forward.predict` on one state (the prepared
  model of the last state is reused: one matrix product and sign checks per call);
* ``predict (new state)``: a fresh :class:`~synth.state.ContactState` every call (validation and
  the per-state inversion of the ``4**K`` mode systems included), as when the configuration
  changes at every step;
* ``ForwardModel.predict``: a model prepared once, called directly.

Each row gives the median and the 90th percentile over ``N`` calls (``time.perf_counter_ns``),
with commands cycling through sliding, sticking (statically indeterminate for the box's face
contact), separating and jamming cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from synth import make_problem
from synth.forward import ForwardModel, predict
from synth.problem_file import load_problem
from synth.state import ContactState, contact_state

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


def _time(fn: Callable[[int], object], calls: int) -> tuple[float, float]:
    """Median and 90th percentile of ``fn(i)`` over ``calls`` calls [us]."""
    for i in range(min(50, calls)):  # warm-up
        fn(i)
    ts = []
    for i in range(calls):
        t0 = time.perf_counter_ns()
        fn(i)
        ts.append(time.perf_counter_ns() - t0)
    ts.sort()
    return statistics.median(ts) / 1e3, ts[int(0.9 * (len(ts) - 1))] / 1e3


def main() -> None:
    """Print the timing table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000, help="calls per row (default 5000)")
    args = ap.parse_args()
    n = args.calls
    rows = []
    for name, st in (("1 contact (corner)", _one_contact()), ("2 contacts (box on table)", _two_contacts()),
                     ("2 contacts (wedge)", _wedge())):
        model = ForwardModel(st)
        states = [dataclasses.replace(st) for _ in range(8)]
        rows.append((name, "predict (same state)", *_time(lambda i, s=st: predict(s, COMMANDS[i % 5]), n)))
        rows.append((name, "predict (new state)",
                     *_time(lambda i, ss=states: predict(dataclasses.replace(ss[i % 8]), COMMANDS[i % 5]), n)))
        rows.append((name, "ForwardModel.predict", *_time(lambda i, m=model: m.predict(COMMANDS[i % 5]), n)))
    w = max(len(r[0]) for r in rows)
    print(f"forward model timing, {n} calls per row (commands cycle through 5 cases)")
    print(f"{'case':<{w}}  {'call':<22} {'median [us]':>12} {'p90 [us]':>10}")
    for name, how, med, p90 in rows:
        print(f"{name:<{w}}  {how:<22} {med:12.1f} {p90:10.1f}")


if __name__ == "__main__":
    main()
