"""What each engine setting of docs/engines.md buys: the cross-check over problems/*.toml per variant.

For every variant (one setting changed from the derived ones) and every problem and command (closed form,
nominal QP): the open-loop comparison (largest angle, largest speed error, mode agreements over the runs whose
prediction is unique) and, with --closed-loop, the closed-loop runs (goals reached), with the wall time.

    python benchmarks/bench_engines.py [--closed-loop] [--variants "derived,noslip 0,..."]
"""

from __future__ import annotations

import argparse
import glob
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

import synth
from synth.engines.crosscheck import MAX_ANGLE_DEG, MAX_SPEED_ERROR, open_loop
from synth.engines.mujoco import MujocoOptions, MujocoPlant
from synth.engines.runs import command_at, run_problem
from synth.engines.settings import CONTACT_TIME, MASS_TIME, TIMESTEP, derive_settings, time_scale
from synth.engines.world import world_of

BASE = MujocoOptions()
#: name -> (MuJoCo options, settings factors)
VARIANTS: dict[str, tuple[MujocoOptions, dict[str, float]]] = {
    "derived": (BASE, {}),
    "impratio 1": (replace(BASE, impratio=1.0), {}),
    "impratio 1 + noslip 10": (replace(BASE, impratio=1.0, noslip_iterations=10), {}),
    "noslip 10": (replace(BASE, noslip_iterations=10), {}),
    "ccd tolerance 1e-6": (replace(BASE, ccd_tolerance=1e-6), {}),
    "solimp .9-.95 (default)": (replace(BASE, solimp=(0.9, 0.95, 0.001, 0.5, 2.0)), {}),
    "solimp .9-.95 + impratio 1": (replace(BASE, impratio=1.0, solimp=(0.9, 0.95, 0.001, 0.5, 2.0)), {}),
    "pyramidal": (replace(BASE, cone="pyramidal"), {}),
    "PGS": (replace(BASE, solver="PGS"), {}),
    "margin 1e-3 size": (replace(BASE, margin=1e-3), {}),
    "contacts 5x softer": (replace(BASE, softness=5.0), {}),
    "Euler integrator": (replace(BASE, integrator="Euler"), {}),
    "no multiccd": (replace(BASE, multiccd=False), {}),
    "timestep 2x": (BASE, {"timestep": 2 * TIMESTEP}),
    "timestep 0.5x": (BASE, {"timestep": 0.5 * TIMESTEP}),
    "timestep 0.25x": (BASE, {"timestep": 0.25 * TIMESTEP}),
    "mass 10x": (BASE, {"mass_time": 10 * MASS_TIME}),
    "mass 0.2x": (BASE, {"mass_time": 0.2 * MASS_TIME}),
    "contact time 0.5x": (BASE, {"contact_time": 0.5 * CONTACT_TIME}),
}


def run_variant(problems: list[synth.Problem], opts: MujocoOptions, factors: dict[str, float],
                closed: bool) -> dict[str, object]:
    """The worst open-loop errors, the agreements and the goals reached of one variant over ``problems``."""
    worst_angle, worst_speed, agree, unique, goals, want, n = 0.0, 0.0, 0, 0, 0, 0, 0
    where_angle = where_speed = ""
    t0 = time.perf_counter()
    for p in problems:
        dist = float(np.linalg.norm(p.p2 - p.p1))
        c = p.command
        s = derive_settings(p.damping, p.size, time_scale(dist, c.speed, c.push, p.size), **factors)
        for m in ("closed-form", "qp"):
            n += 1
            plant = MujocoPlant(world_of(p, s), p.name, opts)
            ol = open_loop(plant, p, command_at(p, m, p.start))
            if ol.status == "unique":
                unique += 1
                agree += int(ol.agree)
                if ol.angle_deg is not None and ol.angle_deg > worst_angle:
                    worst_angle, where_angle = ol.angle_deg, f"{p.name} {m}"
                if ol.speed_ratio is not None and abs(ol.speed_ratio - 1.0) > worst_speed:
                    worst_speed, where_speed = abs(ol.speed_ratio - 1.0), f"{p.name} {m}"
            if closed:
                sim_ok = synth.simulate(p, m).reached_goal
                run = run_problem(plant, p, m)
                want += int(sim_ok)
                goals += int(run.reached_goal and sim_ok)
    out: dict[str, object] = {"angle": worst_angle, "speed": worst_speed, "agree": f"{agree}/{unique}",
                              "where": f"angle: {where_angle}; speed: {where_speed}",
                              "seconds": time.perf_counter() - t0, "runs": n}
    if closed:
        out["goal"] = f"{goals}/{want}"
    return out


def main() -> None:
    """Print one line per variant."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--closed-loop", action="store_true")
    ap.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated names of VARIANTS")
    args = ap.parse_args()
    root = Path(__file__).resolve().parent.parent
    problems = [synth.load_problem(f) for f in sorted(glob.glob(str(root / "problems" / "*.toml")))]
    print(f"MuJoCo {synth.engines.mujoco.engine_version()}, {len(problems)} problems x 2 commands; agreement: "
          f"angle <= {MAX_ANGLE_DEG} deg, speed within {100 * MAX_SPEED_ERROR:g} %, equal modes")
    print(f"{'variant':<22} {'max angle':>10} {'max speed err':>14} {'agree':>7}"
          + (f" {'goal':>7}" if args.closed_loop else "") + f" {'wall':>8}")
    for name in args.variants.split(","):
        opts, factors = VARIANTS[name]
        r = run_variant(problems, opts, factors, args.closed_loop)
        print(f"{name:<22} {r['angle']:>9.3f}° {100 * float(r['speed']):>13.3f}% {r['agree']:>7}"
              + (f" {r['goal']:>7}" if args.closed_loop else "") + f" {r['seconds']:>7.1f}s  ({r['where']})",
              flush=True)


if __name__ == "__main__":
    main()
