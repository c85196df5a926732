"""Certified uncertainty scale over a grid of (push, nominal mu), for the closed form and the tracking QP.

The problem is problems/corner-slow-slide-uncertain.toml: a box corner sliding slowly on a table. For every push
(the |v_f| budget) and nominal friction coefficient of the grid, the script computes both commands and their
certified scale s* (synth.certify.margins.certified_scale: the outcome is unique and in the desired modes for every
plant in s* times the problem's [uncertainty]), draws s* as two heat maps, and draws on each the boundary
s* = 1 of both methods: inside it the whole uncertainty set is certified.

    python examples/margin_heatmap.py [--out DIR] [--n N]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import synth
from synth.certify.margins import certified_scale, uncertainty_box
from synth.errors import SynthError
from synth.report.plot import subplots

ROOT = Path(__file__).resolve().parents[1]


def scale_of(problem: synth.Problem, method: str) -> float:
    """The certified scale of one method's command (0 when there is no command)."""
    try:
        cmd = synth.closed_form_command(problem) if method == "closed form" else synth.synthesize(problem)
    except SynthError:
        return 0.0
    state = synth.contact_state(problem)
    box, _ = uncertainty_box(problem.uncertainty, float(state.contacts[0].mu), len(state.contacts), problem.size)
    return certified_scale(state, cmd.v_c, cmd.desired_modes, box, coarse=True)[0]


def main() -> None:
    """Run the study, print its finding and write its figure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "out"), help="directory of the figure")
    ap.add_argument("--n", type=int, default=9, help="grid points per axis")
    args = ap.parse_args()
    t0 = time.perf_counter()
    base = synth.load_problem(ROOT / "problems" / "corner-slow-slide-uncertain.toml")
    pushes = np.linspace(0.25, 1.5, args.n)
    mus = np.linspace(0.2, 0.5, args.n)
    grids = {m: np.zeros((len(mus), len(pushes))) for m in ("closed form", "QP")}
    for i, mu in enumerate(mus):
        for j, push in enumerate(pushes):
            u = base.uncertainty
            lo, hi = u.mu
            spec = tuple(replace(c, mu=float(mu)) for c in base.contacts)
            p = replace(base, mu=float(mu), contacts=spec, command=replace(base.command, push=float(push)),
                        uncertainty=replace(u, mu=(min(lo, float(mu)), max(hi, float(mu)))))
            for m in grids:
                grids[m][i, j] = scale_of(p, m)
    fig, axes = subplots(2, figsize=(11, 4.2))
    for ax, (m, g) in zip(axes, grids.items(), strict=True):
        im = ax.imshow(np.minimum(g, 3.0), origin="lower", aspect="auto", cmap="viridis", vmin=0, vmax=3,
                       extent=(pushes[0], pushes[-1], mus[0], mus[-1]))
        for other, style in (("closed form", "--"), ("QP", "-")):
            ax.contour(pushes, mus, grids[other], levels=[1.0], colors="w", linestyles=style)
        ax.set_xlabel("push |v_f| [length/s]")
        ax.set_ylabel("nominal mu")
        ax.set_title(f"{m}: certified scale of the [uncertainty] set", fontsize=9)
        fig.colorbar(im, ax=ax, label="certified scale (capped at 3)")
    from matplotlib.lines import Line2D

    def label(m: str) -> str:
        g = grids[m]
        if (g >= 1).all():
            return f"{m}: s* >= 1 everywhere on this grid"
        return f"{m}: s* = 1" if (g >= 1).any() else f"{m}: s* < 1 everywhere on this grid"

    for ax in axes:
        ax.legend([Line2D([], [], color="w", ls="--"), Line2D([], [], color="w")],
                  [label("closed form"), label("QP")], loc="lower right", fontsize=8, facecolor="#444",
                  labelcolor="w")
    fig.suptitle("corner-slow-slide-uncertain: certified scale s* (the whole [uncertainty] set is certified where "
                 "s* >= 1; the white lines are each method's boundary s* = 1)", fontsize=9)
    fig.tight_layout()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "margin_heatmap.png")
    print(f"closed form certifies the whole set at {int((grids['closed form'] >= 1).sum())} of {g.size} grid points, "
          f"the QP at {int((grids['QP'] >= 1).sum())}; wrote {out / 'margin_heatmap.png'} "
          f"in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
