"""How fast long runs stop: SIGINT-to-exit latency of `synth sweep` and `synth compare`, and the time an unreachable
Dask scheduler takes to fail.

Run ``python benchmarks/interrupt.py [--delay S]``. Each row starts the command in its own session, sends SIGINT
after ``--delay`` seconds (default 10; the issue's observation used 25) to the whole process group (a terminal's
Ctrl-C) or to the parent only, and prints the exit code, the seconds from the signal to the exit, whether any
process of the run is left, and what the run said it kept. Targets: exit 130 within 5 s, no process left; the
unreachable scheduler fails within 10 s with exit 1.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PEG_TASK = ROOT / "tasks" / "peg-in-hole-chamfer.toml"
CHAMFER = ROOT / "problems" / "peg-at-chamfer.toml"


def left_over(pgid: int) -> bool:
    """Whether a process of the group is still alive 2 s after the parent exited."""
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return False
        time.sleep(0.05)
    return True


def interrupt(label: str, args: list[str], delay: float, target: str) -> None:
    """One row: run, SIGINT after ``delay`` s, time the exit."""
    p = subprocess.Popen([sys.executable, "-m", "synth", *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True, start_new_session=True)
    time.sleep(delay)
    t0 = time.perf_counter()
    if target == "group":
        os.killpg(p.pid, signal.SIGINT)
    else:
        p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=120)
        dt = f"{time.perf_counter() - t0:6.2f}"
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        _, err = p.communicate()
        dt = " >120"
    kept = next((ln for ln in err.splitlines() if ln.startswith("interrupted")), err.strip().splitlines()[-1:])
    print(f"{label:<44} {target:<6} exit {p.returncode:>4}  {dt} s  left over: {left_over(p.pid)!s:<5}  {kept}")


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--delay", type=float, default=10.0, help="seconds before the SIGINT")
    delay = ap.parse_args().delay
    print(f"SIGINT after {delay:g} s; seconds from the signal to the exit")
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            for target in ("group", "parent"):
                out = Path(tmp) / f"sweep-{workers}-{target}"
                interrupt(f"sweep peg task, 300 samples, {workers} worker(s)",
                          ["sweep", str(PEG_TASK), "--samples", "300", "--workers", str(workers), "--out", str(out)],
                          delay, target)
        for jobs in (1, 2):
            out = Path(tmp) / f"compare-{jobs}"
            interrupt(f"compare 40 problems, {jobs} job(s)",
                      ["compare", *[str(CHAMFER)] * 40, "--out", str(out), "--jobs", str(jobs), "--quiet"],
                      min(delay, 4.0), "group")
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "synth", "sweep", str(CHAMFER), "--samples", "2", "--scheduler",
                        "tcp://127.0.0.1:1"], capture_output=True, text=True, timeout=120)
    print(f"unreachable scheduler tcp://127.0.0.1:1: exit {p.returncode} after {time.perf_counter() - t0:.2f} s: "
          f"{p.stderr.strip()}")


if __name__ == "__main__":
    main()
