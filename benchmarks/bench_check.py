"""Time of ``synth check`` on problem files with one large polygon.

Run ``python benchmarks/bench_check.py [--sizes 250,1000,10000] [--repeat 3]``. For each vertex count ``n`` it writes
two problem files to a temporary directory and times ``python -m synth check FILE`` (wall clock of the whole
process, start-up included, best of ``--repeat``):

- ``fixed``: box-on-table with an extra fixed obstacle, a random star-shaped polygon of ``n`` vertices (random
  angles, radii in [1, 3]) away from the box;
- ``mobile``: a regular ``n``-gon of radius 0.5 (the mobile object) resting on a table at one vertex, contacts
  detected.

Also timed: ``synth.model.polygon.polygon_defects`` alone on the star (in process). The issue's target is under 2 s
for a 10,000-vertex file; the former quadratic check took 3.5 s / 18 s / 37 s at 250 / 500 / 1000 vertices.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from synth.model.simple import polygon_defects


def star(n: int, seed: int = 0) -> np.ndarray:
    """A random star-shaped simple polygon of ``n`` vertices around (20, 3), CCW."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(1.0, 3.0, n)
    return np.column_stack((20 + r * np.cos(ang), 3 + r * np.sin(ang)))


def fmt(v: np.ndarray) -> str:
    """Vertices as a TOML array of [x, y] pairs (exact floats)."""
    return "[" + ", ".join(f"[{float(x)!r}, {float(y)!r}]" for x, y in v) + "]"


def files(n: int, d: Path) -> dict[str, Path]:
    """The two problem files of the benchmark for ``n`` vertices."""
    box = (ROOT / "problems" / "box-on-table.toml").read_text()
    fixed = d / f"fixed-{n}.toml"
    fixed.write_text(box.replace("[start]", f"[[fixed]]\nvertices = {fmt(star(n))}\n\n[start]"))
    t = -np.pi / 2 + np.linspace(0, 2 * np.pi, n + 1)[:-1]
    disc = np.column_stack((0.5 * np.cos(t), 0.5 * np.sin(t)))
    disc[0] = (0.0, -0.5)
    mobile = d / f"mobile-{n}.toml"
    mobile.write_text(f'name = "disc"\nmu = 0.3\n[mobile]\nvertices = {fmt(disc)}\n[[fixed]]\n'
                      "vertices = [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]\n"
                      "[start]\nx = 0.0\ny = 0.5\n[goal]\nx = 1.0\ny = 0.5\n")
    return {"fixed": fixed, "mobile": mobile}


def check_time(path: Path, repeat: int) -> float:
    """Best wall-clock time of ``python -m synth check path`` [s] (exits 0 or raises)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "synth", "check", str(path)], check=True, capture_output=True,
                       cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="250,500,1000,10000")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "synth", "--version"], check=True, capture_output=True)
    print(f"python -m synth --version: {time.perf_counter() - t0:.2f} s (start-up)")
    print(f"{'vertices':>8}  {'check, fixed star':>18}  {'check, mobile n-gon':>20}  {'polygon_defects':>16}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(s) for s in a.sizes.split(",")):
            fs = files(n, Path(tmp))
            v = star(n)
            t1 = time.perf_counter()
            assert polygon_defects(v, 1e-9 * float(np.ptp(v, axis=0).max())) == []
            dt = time.perf_counter() - t1
            print(f"{n:>8}  {check_time(fs['fixed'], a.repeat):>16.2f} s  {check_time(fs['mobile'], a.repeat):>18.2f} s"
                  f"  {dt:>14.3f} s")


if __name__ == "__main__":
    main()
