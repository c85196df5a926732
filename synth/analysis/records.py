"""The specification of each sample of a sweep and its append-only records (``samples.jsonl``): a header with the
run's parameters, then one line per finished sample, so that an interrupted sweep keeps its work and ``--resume``
continues it."""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from synth.analysis.pool import deferred_sigint
from synth.errors import InputError
from synth.io.outputs import atomic_write
from synth.model.problem import Problem
from synth.model.task import Task

#: Name of the per-sample records file in a sweep's output directory.
RECORDS = "samples.jsonl"


#: Records are fsynced at most this often [s] (each is written to the file at once; fsync protects against an OS
#: crash, and costs up to tens of ms on some file systems).
FSYNC_INTERVAL = 1.0


def source_digest(source: Problem | Task) -> str:
    """SHA-256 of the file ``source`` was loaded from (of its pickle when it has no file)."""
    base = source.base if isinstance(source, Task) else source
    f = Path(base.path)
    try:
        if f.is_file():
            return hashlib.sha256(f.read_bytes()).hexdigest()
    except OSError:
        pass
    return "pickle:" + hashlib.sha256(pickle.dumps(source)).hexdigest()


def sweep_header(source: Problem | Task, specs: Sequence[SampleSpec], seed: int, samples: int,
                 scales: Sequence[float]) -> dict[str, Any]:
    """The header record of a sweep: everything its rows depend on."""
    from synth._version import __version__

    base = source.base if isinstance(source, Task) else source
    s0 = specs[0]
    return {"record": "header", "format": 1, "synth": __version__, "source": base.path,
            "source_sha256": source_digest(source), "kind": "task" if isinstance(source, Task) else "problem",
            "seed": int(seed), "samples": int(samples), "scales": [float(x) for x in scales],
            "start_error": [float(x) for x in s0.start_error], "methods": list(s0.methods), "dt": s0.dt,
            "plant": "rigid" if s0.plant is None else s0.plant.name}


#: Header fields that must agree for a sweep to be resumed, and how to name them in a message.
RESUME_FIELDS = {"source_sha256": "file content (SHA-256)", "kind": "kind", "seed": "seed", "samples": "samples",
                 "scales": "scales", "start_error": "start error", "methods": "methods", "dt": "dt",
                 "synth": "synth version", "plant": "plant"}


def _plain(x: Any) -> Any:
    """Python numbers for numpy scalars (for JSON)."""
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    raise TypeError(f"not JSON serializable: {type(x).__name__}")


class SampleRecords:
    """The append-only records of a sweep: a JSON-lines file, one header line (:func:`sweep_header`)
    then one line ``{"record": "sample", "sample": i, "rows": [...]}`` per finished sample, in the
    order they finished; each line is written with one ``write`` call as its sample finishes (a
    kill or crash of the process loses nothing) and fsynced within :data:`FSYNC_INTERVAL` s (an OS
    crash or power loss can lose that last second).

    Open with :meth:`create` (a new file, written atomically with its header) or :meth:`resume`
    (an existing file whose header must match; a torn last line, left by a crash while writing,
    is cut off). ``done`` maps a sample's index to its rows.
    """

    def __init__(self, path: Path, fd: int, done: dict[int, list[dict[str, Any]]]) -> None:
        self.path = path
        self._fd = fd
        self.done = done
        self._synced = time.monotonic()

    @classmethod
    def create(cls, path: str | Path, header: dict[str, Any]) -> SampleRecords:
        """Start a new records file with ``header`` (replacing any file there)."""
        p = Path(path)
        atomic_write(p, json.dumps(header, allow_nan=True) + "\n")
        return cls(p, os.open(p, os.O_WRONLY | os.O_APPEND), {})

    @classmethod
    def resume(cls, path: str | Path, header: dict[str, Any]) -> SampleRecords:
        """Open existing records to continue them; :class:`synth.errors.InputError` when there are none,
        they are not a sweep's records, or their header differs from ``header``."""
        p = Path(path)
        try:
            raw = p.read_bytes()
        except FileNotFoundError:
            raise InputError(f"--resume: no records {p} to resume from (they are written by a sweep with "
                             f"--out {p.parent}); run without --resume to start") from None
        except OSError as exc:
            raise InputError(f"--resume: cannot read {p} ({exc.strerror or exc})") from None
        good = raw.rfind(b"\n") + 1           # a last line without its newline was cut by a crash
        lines = raw[:good].split(b"\n")[:-1]
        if not lines:
            raise InputError(f"--resume: {p} is empty; run without --resume to start")
        try:
            head = json.loads(lines[0])
        except ValueError:
            head = None
        if not isinstance(head, dict) or head.get("record") != "header":
            raise InputError(f"--resume: {p} does not start with a sweep's header record")
        diff = [f"{label} {head.get(k)!r} there, {header[k]!r} here" for k, label in RESUME_FIELDS.items()
                if head.get(k) != header[k]]
        if diff:
            raise InputError(f"--resume: {p} holds another sweep: " + "; ".join(diff) + ". Resume with the same "
                             "FILE and options, or run without --resume to start over")
        done: dict[int, list[dict[str, Any]]] = {}
        n = int(header["samples"])
        for k, line in enumerate(lines[1:], 2):
            try:
                rec = json.loads(line)
                i, rows = rec["sample"], rec["rows"]
                ok = rec.get("record") == "sample" and isinstance(i, int) and 0 <= i < n and isinstance(rows, list)
            except (ValueError, KeyError, TypeError):
                ok = False
            if not ok:
                raise InputError(f"--resume: {p} line {k} is not a sample record; the file is damaged")
            done.setdefault(i, rows)
        if good < len(raw):
            with open(p, "rb+") as fh:
                fh.truncate(good)
        return cls(p, os.open(p, os.O_WRONLY | os.O_APPEND), done)

    def append(self, index: int, rows: list[dict[str, Any]]) -> None:
        """Record sample ``index`` (once; a repeat is ignored): one line, written at once, fsynced within
        :data:`FSYNC_INTERVAL` s (and at :meth:`close`)."""
        if index in self.done:
            return
        line = json.dumps({"record": "sample", "sample": index, "rows": rows}, default=_plain, allow_nan=True)
        data = (line + "\n").encode("utf-8")
        with deferred_sigint():
            n = os.write(self._fd, data)
            while n < len(data):                 # regular files take it all at once; be safe anyway
                n += os.write(self._fd, data[n:])
            self.done[index] = rows
        if time.monotonic() - self._synced >= FSYNC_INTERVAL:
            os.fsync(self._fd)
            self._synced = time.monotonic()

    def close(self) -> None:
        """Flush to disk and close."""
        if self._fd >= 0:
            try:
                os.fsync(self._fd)
            finally:
                os.close(self._fd)
                self._fd = -1


class SecondPlant(Protocol):
    """A second plant every sample also runs in, beside synth's rigid model (a physics engine:
    :class:`synth.engines.sweep.EnginePlant`); picklable, like the spec that carries it."""

    @property
    def name(self) -> str:
        """The plant's name (``"mujoco"``), recorded in the sweep's header."""
        ...

    def labels(self, methods: tuple[str, ...]) -> tuple[str, ...]:
        """The method labels of its rows, one per method (``"qp@mujoco"``)."""
        ...

    def rows(self, source: Problem | Task, plant: Problem | Task, goal_offsets: tuple[float, ...],
             methods: tuple[str, ...], row0: dict[str, Any], dt: float | None,
             goal_slack: float) -> list[dict[str, Any]]:
        """One row per method: ``source``'s commands run in this plant's model of the drawn world ``plant``."""
        ...


@dataclass(frozen=True)
class SampleSpec:
    """What one sample needs; picklable (sent to worker processes or Dask workers)."""

    source: Problem | Task
    index: int
    seed: np.random.SeedSequence
    scale: float
    start_error: tuple[float, float, float]
    methods: tuple[str, ...]
    dt: float | None
    plant: SecondPlant | None = None
