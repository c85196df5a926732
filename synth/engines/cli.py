"""``synth crosscheck FILE... --engine mujoco [--closed-loop] [--json]``: synth's commands on an engine.

This module only builds the subcommand's parser (cheap, for ``synth --help``); the work is imported in
:func:`cmd_crosscheck`.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

ENGINE_CHOICES = ("mujoco", "drake")


def add_crosscheck_parser(sub: Any) -> None:
    """Register ``crosscheck`` on the subparsers ``sub`` of ``synth``'s parser."""
    s = sub.add_parser(
        "crosscheck", help="run synth's commands on MuJoCo or Drake and compare with synth's predictions",
        description="For every problem file and command (closed form, QP): run the command on a physics engine "
        "(inertia, compliant contact) open loop over the first 5% of the motion and compare the engine's mean "
        "velocity and contact modes with synth's prediction at the mid-window pose; with --closed-loop, also run "
        "the whole motion with synth re-planning every control period from the engine's pose (docs/engines.md). "
        "Needs pip install 'synth[mujoco]' or 'synth[drake]'. Exit code 0 when every run agrees (an ambiguous "
        "prediction agrees when the engine takes one of its branches) and every closed loop reaches the goal "
        "whenever synth's own simulation does, 3 otherwise.")
    s.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML)")
    s.add_argument("--engine", choices=ENGINE_CHOICES, default="mujoco", help="the plant (default mujoco)")
    s.add_argument("--method", choices=["closed-form", "qp", "both"], default="both",
                   help="which command (default both)")
    s.add_argument("--closed-loop", action="store_true", help="also run the closed loop to the goal")
    s.add_argument("--json", action="store_true", help="print one JSON document per run, in a list")
    s.set_defaults(func=cmd_crosscheck)


def _num(x: float | None, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def crosscheck_table(rows: list[dict[str, Any]], closed: bool) -> str:
    """The text table of ``synth crosscheck``: one line per problem and command, then the totals."""
    head = (f"{'problem':<30} {'method':<12} {'prediction':<10} {'modes engine / synth':<36} {'angle':>8} "
            f"{'speed':>8} {'open':<5}" + (f" {'closed loop (synth)':<24}" if closed else "") + f" {'cost':>7}")
    lines = [head]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['problem']:<30} {r['method']:<12} error: {r['error']}")
            continue
        o = r["open_loop"]
        me, mp = ",".join(o["modes_engine"]), ",".join(o["modes_predicted"])
        modes = me if me == mp else f"{me} / {mp}"
        status = o["status"] if o["status"] != "ambiguous" else f"branch {o['branch']}/{len(o['branches'])}"
        line = (f"{r['problem'][:30]:<30} {r['method']:<12} {status:<10} {modes[:36]:<36} "
                f"{_num(o['angle_deg'], '.3f'):>8} {_num(o['speed_ratio'], '.5f'):>8} "
                f"{'ok' if o['agree'] else 'DIFF':<5}")
        cost = o["wall_time"]
        if closed:
            c = r["closed_loop"]
            cl = f"{c['reason']} ({'goal' if c['synth_reached_goal'] else 'no goal'})"
            line += f" {cl:<24}"
            cost += c["wall_time"]
        lines.append(line + f" {cost:>6.2f}s")
    ok = [r for r in rows if "error" not in r]
    uniq = [r for r in ok if r["open_loop"]["status"] == "unique"]
    amb = [r for r in ok if r["open_loop"]["status"] != "unique"]
    lines.append(f"open loop: {sum(r['open_loop']['agree'] for r in uniq)} of {len(uniq)} runs with a unique "
                 f"prediction agree (modes equal, angle <= 0.5 deg, speed within 2 %)")
    for r in amb:
        lines.append(f"  {r['problem']} ({r['method']}): {r['open_loop']['note']}")
    if closed:
        want = [r for r in ok if r["closed_loop"]["synth_reached_goal"]]
        lines.append(f"closed loop: {sum(r['closed_loop']['reached_goal'] for r in ok)} of {len(ok)} runs reach the "
                     f"goal; {sum(r['closed_loop']['reached_goal'] for r in want)} of the {len(want)} that synth's "
                     "own simulation completes")
    if ok:
        lines.append(f"engine {ok[0]['engine']} {ok[0]['engine_version']}; cost per run (open"
                     + (" + closed" if closed else "") + f" loop) {_mean_cost(ok, closed):.2f} s on average")
    bad = len(rows) - len(ok)
    if bad:
        lines.append(f"{bad} run(s) had no command (see 'error')")
    return "\n".join(lines)


def _mean_cost(rows: list[dict[str, Any]], closed: bool) -> float:
    tot = [r["open_loop"]["wall_time"] + (r["closed_loop"]["wall_time"] if closed else 0.0) for r in rows]
    return sum(tot) / len(tot)


def cmd_crosscheck(args: argparse.Namespace) -> int:
    """Run the cross-checks and print the table (or JSON); exit 0 when everything agrees, 3 otherwise."""
    from synth.engines import require
    from synth.engines.crosscheck import crosscheck
    from synth.errors import SynthError
    from synth.io.problem_file import load_problem

    require(args.engine)                       # before loading anything: a missing engine is one clear error
    problems = [load_problem(f) for f in args.files]
    methods = ["closed-form", "qp"] if args.method == "both" else [args.method]
    mode = "closed" if args.closed_loop else "open"
    rows: list[dict[str, Any]] = []
    for p in problems:
        for m in methods:
            try:
                rows.append(crosscheck(p, m, mode, args.engine).to_dict())
            except SynthError as exc:
                rows.append({"problem": p.name, "path": p.path, "method": m, "engine": args.engine,
                             "error": str(exc)})
    if args.json:
        print(json.dumps(rows, indent=2, default=float))
    else:
        print(crosscheck_table(rows, args.closed_loop))
    good = all("error" not in r and r["agree"] for r in rows)
    sys.stdout.flush()
    return 0 if good else 3
