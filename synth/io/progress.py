"""A minimal progress bar on stderr, shown only when work lasts more than a second."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "simulate") as bar: bar.update(k)``; silent for runs under ``delay`` s
    or when ``enabled`` is False."""

    def __init__(self, total: int, label: str, *, enabled: bool = True, delay: float = 1.0) -> None:
        self.total = max(1, total)
        self.label = label
        self.enabled = enabled and sys.stderr.isatty() or (enabled and _force())
        self.delay = delay
        self.t0 = time.perf_counter()
        self.last = 0.0
        self.shown = False

    def update(self, done: int) -> None:
        """Report ``done`` units finished."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.t0 < self.delay or now - self.last < 0.1:
            return
        self.last = now
        self.shown = True
        frac = min(1.0, done / self.total)
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        sys.stderr.write(f"\r{self.label} [{bar}] {done}/{self.total} {now - self.t0:.1f}s")
        sys.stderr.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _force() -> bool:
    import os

    return os.environ.get("SYNTH_PROGRESS") == "1"
