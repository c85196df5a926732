"""A Monte Carlo study through synth.sweep: the closed form against the robust QP on the same perturbed plants.

The problem is problems/corner-slow-slide-uncertain.toml. Every sample draws one plant from the problem's
[uncertainty] (friction, normals, contact positions, start pose) scaled by 0.5, 1 or 1.5, and runs both methods in
it; the script prints the success rates with Wilson intervals and the paired table with the exact McNemar p-value,
and draws success against scale.

    python examples/monte_carlo.py [--out DIR] [--samples N] [--workers K]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from synth.analysis.sweep import sweep
from synth.io.task_file import load_source
from synth.report.sweep import plot_success, summary_text

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Run the study, print its finding and write its figure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "out"), help="directory of the figure")
    ap.add_argument("--samples", type=int, default=45)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    t0 = time.perf_counter()
    res = sweep(load_source(ROOT / "problems" / "corner-slow-slide-uncertain.toml"), args.samples, seed=3,
                scales=(0.5, 1.0, 1.5), workers=args.workers)
    s = res.summary()
    print(summary_text(s))
    p = s["paired"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plot_success(res, out / "monte_carlo.png")
    print(f"only the robust QP succeeded in {p['only qp']} samples, only the closed form in {p['only closed-form']} "
          f"(McNemar p = {p['mcnemar_p']:.3g}); wrote {out / 'monte_carlo.png'} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
