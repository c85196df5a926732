"""Certified uncertainty scale against the push budget, for the closed form, the tracking QP and the max-margin command.

The problem is problems/peg-at-chamfer.toml: a peg corner sliding down a chamfer. For each push the script
computes the three commands and their certified scale (synth.margins: the outcome is unique and in the desired
modes for every plant in s* times the problem's [uncertainty]) and draws s* against the push: the max-margin
command is never below the closed form, and shows how much margin the tracking QP gives up for tracking.

    python examples/scale_vs_push.py [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import synth
from synth.errors import SynthError
from synth.report.plot import subplots

ROOT = Path(__file__).resolve().parents[1]
MAKERS = {"closed form": lambda p: synth.closed_form_command(p), "tracking QP": lambda p: synth.synthesize(p),
          "max-margin": lambda p: synth.synthesize(p, objective="max-margin")}


def main() -> None:
    """Run the study, print its finding and write its figure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "out"), help="directory of the figure")
    ap.add_argument("--n", type=int, default=6, help="push values")
    args = ap.parse_args()
    t0 = time.perf_counter()
    base = synth.load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    pushes = np.linspace(0.15, 1.0, args.n)
    scales: dict[str, list[float]] = {m: [] for m in MAKERS}
    for push in pushes:
        p = replace(base, command=replace(base.command, push=float(push)))
        for m, make in MAKERS.items():
            try:
                scales[m].append(synth.margins(p, make(p).v_c).certified_scale)
            except SynthError:
                scales[m].append(0.0)
    fig, ax = subplots(figsize=(6, 4))
    for (m, s), mk in zip(scales.items(), ("o-", "s-", "^-"), strict=True):
        ax.plot(pushes, s, mk, label=m)
    ax.axhline(1.0, color="k", lw=0.8, ls=":", label="the whole [uncertainty] set")
    ax.set_xlabel("push budget |v_c - v_t| [length/s]")
    ax.set_ylabel("certified scale s*")
    ax.set_title("peg-at-chamfer: certified scale against the push budget", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "scale_vs_push.png")
    worst = min(mm - cf for mm, cf in zip(scales["max-margin"], scales["closed form"], strict=True))
    print(f"max-margin minus closed form, smallest over the pushes: {worst:.3g}; wrote {out / 'scale_vs_push.png'} "
          f"in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
