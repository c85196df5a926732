"""Monte Carlo uncertainty-margin analysis: ``synth sweep FILE --samples N``.

Every sample draws a plant (:mod:`synth.analysis.plant`: a physically consistent perturbed world and start)
from the problem's or task's ``[uncertainty]`` scaled by one of ``scales``, and runs the closed-loop
simulation in it with the closed-form command and with the robust QP command (synthesized over the
file's uncertainty set at every step). The output: success rates with Wilson 95% intervals per
method and scale, margin distributions, a CSV with one row per sample and method, a JSON summary
and plots. Description: ``docs/sweep.md``.

Reproducibility: sample ``i`` gets the ``i``-th child of ``numpy.random.SeedSequence(seed)`` and
scale ``scales[i % len(scales)]``, so the results do not depend on where or in which order the
samples run (in process, a local process pool, or a Dask cluster).

Records and interruption: with ``records=PATH`` every finished sample is appended to a JSON-lines
file as it finishes (:class:`SampleRecords`, flushed and fsynced; a header line carries the run's
parameters), ``resume=True`` continues from such a file, and a Ctrl-C stops the run within a
couple of seconds with :class:`synth.analysis.pool.Interrupted` carrying the partial :class:`SweepResult`.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import pickle
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synth.analysis.plant import default_start_error, draw_plant
from synth.analysis.pool import Interrupted, deferred_sigint, process_pool
from synth.analysis.simulation import SimulationResult, _key, simulate_safely
from synth.analysis.task import Task, TaskResult, is_task_data, make_task, run_task
from synth.checks import MAX_PROCESSES, check_count, check_number, show
from synth.errors import InputError, SynthError
from synth.io.outputs import OutputDir, atomic_write
from synth.io.progress import Progress
from synth.model.problem import Problem

#: Default scales of the uncertainty set (and of the start error).
DEFAULT_SCALES = (0.25, 0.5, 1.0, 1.5, 2.0)
METHODS = ("closed-form", "qp")
#: Most samples of one sweep: its 95% intervals are then within +-0.3%, and every sample's seed and rows are
#: kept in memory.
MAX_SAMPLES = 100_000
#: The goal tolerance of a run is ``1e-3 size + GOAL_SLACK * d``, ``d`` the model-plant goal offset
#: (:func:`synth.analysis.plant.goal_offset`): the controller steers toward the model's goal along the plant's
#: C-face and settles near, not exactly at, the plant's nearest configuration.
GOAL_SLACK = 2.0
Z95 = 1.959963984540054
#: Seconds to wait for a Dask scheduler to answer before giving up.
DASK_CONNECT_TIMEOUT = 5.0
#: Name of the per-sample records file in a sweep's output directory.
RECORDS = "samples.jsonl"
#: Records are fsynced at most this often [s] (each is written to the file at once; fsync protects against an OS
#: crash, and costs up to tens of ms on some file systems).
FSYNC_INTERVAL = 1.0


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion ``successes / n`` (default 95%).

    ``(p + z^2 / 2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)``; ``(0, 1)`` for ``n = 0``.
    """
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    lo = 0.0 if successes == 0 else max(0.0, min(p, c - h))
    hi = 1.0 if successes == n else min(1.0, max(p, c + h))
    return (lo, hi)


def load_source(path: str | Path) -> Problem | Task:
    """Load a problem file or a task file (a file with ``[[steps]]``)."""
    from synth.io.problem_file import make_problem, read_toml

    p = str(path)
    data = read_toml(path)  # the problem files' reader: the same errors (missing, unreadable, not TOML, ...)
    return make_task(data, path=p) if is_task_data(data) else make_problem(data, path=p)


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
    plant: str = "rigid"


def _min_normal_force(sims: Sequence[SimulationResult], desired: Sequence[set[str]]) -> float:
    best = math.inf
    for sim, keys in zip(sims, desired, strict=True):
        for s in sim.steps:
            for k, ln in zip(s.contacts, s.lam_n, strict=True):
                if k in keys:
                    best = min(best, ln)
    return best if math.isfinite(best) else math.nan


def _fmt(x: Any) -> Any:
    if isinstance(x, (bool, np.bool_)):
        return int(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return x


def run_sample(spec: SampleSpec) -> list[dict[str, Any]]:
    """Draw the plant of one sample and run every method in it: one row per method."""
    rng = np.random.default_rng(spec.seed)
    src = spec.source
    base = src.base if isinstance(src, Task) else src
    row0: dict[str, Any] = {"sample": spec.index, "scale": spec.scale}
    try:
        ps = draw_plant(src, rng, scale=spec.scale, start_error=spec.start_error)
    except RuntimeError as exc:
        return [{**row0, "method": m, "success": 0, "reason": "invalid-plant", "message": str(exc)}
                for m in spec.methods]
    pert = ps.perturbation
    row0.update({"magnitude": pert.magnitude(base.uncertainty, base.mu, spec.start_error), "attempts": ps.attempts,
                 "mu": math.nan if pert.mu is None else pert.mu})
    for f, (th, sh) in enumerate(zip(pert.fixed_theta, pert.fixed_shift, strict=True)):
        row0[f"fixed{f}_theta"] = th
        row0[f"fixed{f}_shift"] = sh
    row0.update({"grasp_theta": pert.grasp_theta, "grasp_shift": pert.grasp_shift,
                 "start_dx": pert.start_error[0], "start_dy": pert.start_error[1], "start_dphi": pert.start_error[2],
                 "start_x": ps.plant.start.x, "start_y": ps.plant.start.y, "start_phi": ps.plant.start.phi,
                 "goal_offset": max(ps.goal_offsets)})
    rows = []
    for m in spec.methods:
        row = dict(row0, method=m)
        if isinstance(src, Task):
            assert isinstance(ps.plant, Task)
            tr: TaskResult = run_task(src, m, plant=ps.plant, start=ps.plant.start, dt=spec.dt,
                                      goal_slack=[GOAL_SLACK * d for d in ps.goal_offsets])
            sims = [s.simulation for s in tr.steps if s.simulation is not None]
            desired = [{_key(c) for c in src.steps[s.index].contacts} for s in tr.steps if s.simulation is not None]
            last = sims[-1] if sims else None
            failed = tr.failed_step
            row.update({"success": int(tr.success), "reason": tr.reason,
                        "message": "" if failed is None else failed.message,
                        "steps_done": sum(1 for s in tr.steps if s.success), "control_steps": tr.control_steps,
                        "final_error": math.nan if last is None else last.final_error,
                        "min_normal_force": _min_normal_force(sims, desired),
                        "max_penetration": tr.max_penetration})
        else:
            assert isinstance(ps.plant, Problem)
            sim = simulate_safely(src, m, plant=ps.plant, start=ps.plant.start,
                                  goal_tol=1e-3 * src.size + GOAL_SLACK * ps.goal_offsets[0], dt=spec.dt,
                                  uncertainty=src.uncertainty if m == "qp" else None)
            row.update({"success": int(sim.reached_goal), "reason": sim.reason,
                        "message": "" if sim.reached_goal else sim.message, "steps_done": int(sim.reached_goal),
                        "control_steps": len(sim.steps), "final_error": sim.final_error,
                        "min_normal_force": _min_normal_force([sim], [{_key(c) for c in src.contacts}]),
                        "max_penetration": sim.max_penetration})
        rows.append(row)
    if spec.plant != "rigid":  # the same plant in an engine (synth.engines.sweep)
        from synth.engines.sweep import engine_rows

        rows += engine_rows(src, ps.plant, ps.goal_offsets, spec.methods, spec.plant, row0, spec.dt, GOAL_SLACK)
    return rows


def _stats(rows: list[dict[str, Any]]) -> dict[str, Any]:
    n = len(rows)
    k = sum(int(r["success"]) for r in rows)
    lo, hi = wilson_interval(k, n)

    def q(key: str, qs: Sequence[float]) -> dict[str, float | None]:
        v = np.array([float(r[key]) for r in rows if key in r and not math.isnan(float(r[key]))])
        out: dict[str, float | None] = {}
        for name, x in zip(("min", "p05", "median", "p95", "max"), qs, strict=False):
            out[name] = float(np.quantile(v, x)) if v.size else None
        return out

    return {"n": n, "successes": k, "rate": k / n if n else None, "wilson95": [lo, hi],
            "reasons": dict(sorted(Counter(str(r["reason"]) for r in rows).items())),
            "min_normal_force": q("min_normal_force", (0.0, 0.05, 0.5, 0.95, 1.0)),
            "final_error": q("final_error", (0.0, 0.05, 0.5, 0.95, 1.0)),
            "control_steps": q("control_steps", (0.0, 0.05, 0.5, 0.95, 1.0))}


@dataclass
class SweepResult:
    """Rows (one per sample and method, in sample order) and the sweep's settings.

    ``samples`` is the number of samples asked for; an interrupted sweep has rows for fewer
    (``samples_done``, ``partial``).
    """

    source: Problem | Task
    rows: list[dict[str, Any]]
    seed: int
    samples: int
    scales: tuple[float, ...]
    start_error: tuple[float, float, float]
    methods: tuple[str, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    #: Samples taken from the records of an earlier run (``resume=True``) rather than run now.
    resumed: int = 0

    @property
    def samples_done(self) -> int:
        """Number of samples with rows."""
        return len({r["sample"] for r in self.rows})

    @property
    def partial(self) -> bool:
        """Whether fewer samples finished than were asked for (an interrupted sweep)."""
        return self.samples_done < self.samples

    def partial_note(self) -> str:
        """``"partial: k of N samples"`` for a partial sweep, ``""`` otherwise."""
        return f"partial: {self.samples_done} of {self.samples} samples" if self.partial else ""

    def by_method(self, method: str, scale: float | None = None) -> list[dict[str, Any]]:
        """The rows of ``method`` (at ``scale`` when given)."""
        return [r for r in self.rows if r["method"] == method and (scale is None or r["scale"] == scale)]

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: success rates with Wilson 95% intervals, overall and per scale, and
        margin distributions per method; the paired outcome counts of the first two methods."""
        base = self.source.base if isinstance(self.source, Task) else self.source
        u = base.uncertainty
        out: dict[str, Any] = {
            "source": base.path, "name": base.name, "kind": "task" if isinstance(self.source, Task) else "problem",
            "samples": self.samples, "samples_done": self.samples_done, "partial": self.partial,
            "seed": self.seed, "scales": list(self.scales),
            "start_error": list(self.start_error),
            "uncertainty": None if u is None else {"mu": None if u.mu is None else list(u.mu),
                                                   "normal_angle": u.normal_angle, "position": u.position},
            "methods": {}, **self.meta}
        for m in self.methods:
            out["methods"][m] = {"overall": _stats(self.by_method(m)),
                                 "by_scale": {repr(s): _stats(self.by_method(m, s)) for s in self.scales}}
        if len(self.methods) >= 2:
            a, b = self.methods[:2]
            sa = {r["sample"]: int(r["success"]) for r in self.by_method(a)}
            sb = {r["sample"]: int(r["success"]) for r in self.by_method(b)}
            pairs = Counter((sa[i], sb[i]) for i in sa)
            out["paired"] = {"methods": [a, b], "both": pairs[(1, 1)], f"only {a}": pairs[(1, 0)],
                             f"only {b}": pairs[(0, 1)], "neither": pairs[(0, 0)]}
        return out

    def columns(self) -> list[str]:
        """CSV columns: every key of every row, in first-seen order."""
        cols: list[str] = []
        for r in self.rows:
            for k in r:
                if k not in cols:
                    cols.append(k)
        return cols

    def csv_text(self) -> str:
        """The CSV (see :meth:`write_csv`) as a string."""
        cols = self.columns()
        fh = io.StringIO(newline="")
        if self.partial:
            fh.write(f"# {self.partial_note()} (an interrupted sweep; --resume continues it)\r\n")
        w = csv.writer(fh)
        w.writerow(cols)
        for r in self.rows:
            w.writerow([_fmt(r.get(c, "")) for c in cols])
        return fh.getvalue()

    def write_csv(self, path: str | Path) -> None:
        """One row per sample and method, every sampled parameter and outcome (floats as ``repr``),
        written atomically; a partial sweep's file starts with a ``# partial: k of N samples`` line."""
        atomic_write(path, self.csv_text())

    def write(self, out: str | Path | OutputDir) -> dict[str, str]:
        """Write ``samples.csv``, ``summary.json``, ``success_vs_uncertainty.png`` and ``margins.png``
        into directory ``out`` (each atomically); returns their paths.

        ``out`` is a path or a :class:`synth.io.outputs.OutputDir` (a path: the previous sweep's files
        there are removed first, apart from its records ``samples.jsonl``).
        """
        d = out if isinstance(out, OutputDir) else OutputDir(out, "sweep", keep=(RECORDS,))
        names = {"csv": "samples.csv", "summary": "summary.json", "success_plot": "success_vs_uncertainty.png",
                 "margins_plot": "margins.png"}
        files = {k: str(d.root / v) for k, v in names.items()}
        if RECORDS in d.files:
            files = {"records": str(d.root / RECORDS), **files}
        d.write_text(names["csv"], self.csv_text())
        with d.atomic(names["success_plot"]) as tmp:
            plot_success(self, tmp)
        with d.atomic(names["margins_plot"]) as tmp:
            plot_margins(self, tmp)
        s = self.summary()
        s["files"] = files
        d.write_text(names["summary"], json.dumps(s, indent=2, default=float) + "\n")
        return files


def sample_specs(source: Problem | Task, samples: int, *, seed: int = 0, scales: Sequence[float] = DEFAULT_SCALES,
                 start_error: Sequence[float] | None = None, methods: Sequence[str] = METHODS,
                 dt: float | None = None, plant: str = "rigid") -> list[SampleSpec]:
    """The samples of a sweep: sample ``i`` has the ``i``-th child seed of ``SeedSequence(seed)`` and
    scale ``scales[i % len(scales)]``."""
    base = source.base if isinstance(source, Task) else source
    se = default_start_error(base.uncertainty) if start_error is None else tuple(float(x) for x in start_error)
    if len(se) != 3:
        raise ValueError(f"start_error must be three numbers (dx, dy, dphi), got {se!r}")
    children = np.random.SeedSequence(seed).spawn(samples)
    sc = tuple(float(s) for s in scales)
    return [SampleSpec(source, i, children[i], sc[i % len(sc)], (se[0], se[1], se[2]), tuple(methods), dt, plant)
            for i in range(samples)]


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
    from synth import __version__

    base = source.base if isinstance(source, Task) else source
    s0 = specs[0]
    return {"record": "header", "format": 1, "synth": __version__, "source": base.path,
            "source_sha256": source_digest(source), "kind": "task" if isinstance(source, Task) else "problem",
            "seed": int(seed), "samples": int(samples), "scales": [float(x) for x in scales],
            "start_error": [float(x) for x in s0.start_error], "methods": list(s0.methods), "dt": s0.dt,
            "plant": s0.plant}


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


def sweep(source: Problem | Task, samples: int, *, seed: int = 0, workers: int | None = None,
          scheduler: str | None = None, scales: Sequence[float] = DEFAULT_SCALES,
          start_error: Sequence[float] | None = None, methods: Sequence[str] = METHODS, dt: float | None = None,
          progress: bool = False, records: str | Path | None = None, resume: bool = False,
          plant: str = "rigid") -> SweepResult:
    """Run a Monte Carlo sweep of ``source`` (a problem or a task).

    Parameters
    ----------
    source : Problem or Task
        What to sweep (see :func:`load_source`).
    samples : int
        Number of plants drawn; each runs every method.
    seed : int
        Root seed; the same seed gives identical rows wherever the samples run.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``); 1 runs in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler: run the samples there with ``client.map``.
    scales : sequence of float
        Scales of the uncertainty set (and of the start error), cycled over the samples.
    start_error : (dx, dy, dphi), optional
        Bounds of the start-pose error at scale 1 [length, length, rad]; default
        ``(position, position, normal_angle)`` of the uncertainty set.
    methods : sequence of str
        ``"closed-form"`` and/or ``"qp"``.
    dt : float, optional
        Control period passed to the simulator (default: the simulator's).
    progress : bool
        Progress bar on stderr.
    records : path, optional
        Append every finished sample to this JSON-lines file as it finishes (:class:`SampleRecords`).
    resume : bool
        Continue from ``records`` (same parameters, else :class:`synth.errors.InputError`): only the
        samples not recorded there run, and the result is the one of an uninterrupted run.
    plant : str
        ``"rigid"`` (synth's model), or ``"mujoco"`` / ``"drake"``: every sample also runs each method in that
        engine (rows of method ``"<method>@<engine>"``, :mod:`synth.engines.sweep`).

    Raises
    ------
    synth.analysis.pool.Interrupted
        On Ctrl-C (a :class:`KeyboardInterrupt`): the workers are stopped and ``.result`` is the
        partial :class:`SweepResult` of the samples that finished (all of them in ``records``).
    SynthError
        The Dask scheduler cannot be reached, or is lost mid-run (the finished samples stay in
        ``records``).
    """
    if not isinstance(source, (Problem, Task)):
        raise InputError(f"source must be a Problem or a Task (see load_source), got {type(source).__name__}")
    check_count(samples, "samples", 1, MAX_SAMPLES)
    check_count(seed, "seed", 0)
    if workers is not None:
        check_count(workers, "workers", 1, MAX_PROCESSES)
    if (isinstance(methods, str) or not methods or len(set(methods)) != len(methods)
            or any(m not in METHODS for m in methods)):
        raise InputError(f"methods = {show(methods)}; valid: one or both of {', '.join(METHODS)}, each once")
    if dt is not None:
        check_number(dt, "dt", 0.0, lo_open=True, why="the control period [s]")
    if isinstance(scales, str) or not isinstance(scales, Sequence) or not scales:
        raise InputError(f"scales = {show(scales)}; valid: one or more numbers in (0, 1000]")
    for k, x in enumerate(scales):
        check_number(x, f"scales[{k}]", 0.0, 1e3, lo_open=True, why="a factor on the uncertainty set")
    if start_error is not None and (isinstance(start_error, str) or len(start_error) != 3):
        raise InputError(f"start_error = {show(start_error)}; valid: three numbers (dx, dy, dphi) >= 0")
    for k, x in enumerate(() if start_error is None else start_error):
        check_number(x, f"start_error[{k}]", 0.0)
    if resume and records is None:
        raise InputError("resume=True needs records (the file to resume from)")
    methods_out = tuple(methods)
    if plant != "rigid":
        from synth.engines.sweep import check_plant, engine_method

        check_plant(plant)
        methods_out += tuple(engine_method(m, plant) for m in methods)
    specs = sample_specs(source, samples, seed=seed, scales=scales, start_error=start_error, methods=methods, dt=dt,
                         plant=plant)
    scales_t = tuple(float(s) for s in scales)
    log: SampleRecords | None = None
    if records is not None:
        header = sweep_header(source, specs, seed, samples, scales_t)
        log = SampleRecords.resume(records, header) if resume else SampleRecords.create(records, header)
    results: dict[int, list[dict[str, Any]]] = {} if log is None else log.done
    resumed = len(results)
    todo = [s for s in specs if s.index not in results]
    k = (os.cpu_count() or 1) if workers is None else workers
    where = f"dask {scheduler}" if scheduler is not None else f"local, {k} worker{'s' if k != 1 else ''}"
    label = f"sweep {source.name}"
    interrupted = False
    try:
        with Progress(samples, label, enabled=progress) as bar:
            def record(i: int, rows: list[dict[str, Any]]) -> None:
                if log is not None:
                    log.append(i, rows)
                else:
                    results.setdefault(i, rows)
                bar.update(len(results))

            if not todo:
                pass
            elif scheduler is not None:
                _run_dask(todo, scheduler, record)
            elif k <= 1:
                for s in todo:
                    record(s.index, run_sample(s))
            else:
                _run_pool(todo, k, record)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if log is not None:
            log.close()
    rows = [r for i in sorted(results) for r in results[i]]
    res = SweepResult(source, rows, seed, samples, scales_t, specs[0].start_error, methods_out, {"executor": where},
                      resumed)
    if interrupted:
        raise Interrupted(res, len(results), samples)
    return res


def _run_pool(specs: list[SampleSpec], workers: int, record: Callable[[int, list[dict[str, Any]]], None]) -> None:
    with process_pool(workers) as pool:
        for spec, fut in pool.imap_unordered(run_sample, specs):
            record(spec.index, fut.result())


def _run_dask(specs: list[SampleSpec], address: str, record: Callable[[int, list[dict[str, Any]]], None]) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise SynthError("--scheduler needs dask.distributed: pip install 'synth[dask]'") from exc
    from concurrent.futures import CancelledError

    try:
        client = Client(address, timeout=DASK_CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SynthError(f"cannot reach the Dask scheduler at {address} within {DASK_CONNECT_TIMEOUT:g} s: "
                         f"{exc}") from None
    with client:
        futs = client.map(run_sample, specs, pure=False)
        index = {f.key: s.index for f, s in zip(futs, specs, strict=True)}
        try:
            for f in as_completed(futs):
                try:
                    rows = f.result()
                except (CancelledError, OSError) as exc:    # cancelled when the connection is lost, or comm errors
                    raise SynthError(f"lost the Dask scheduler at {address} mid-run ({type(exc).__name__}: "
                                     f"{exc}); the samples that finished are kept in the records (--resume "
                                     "continues)") from None
                record(index[f.key], rows)
        except BaseException:
            with contextlib.suppress(Exception):
                client.cancel(futs)
            raise


def plot_success(res: SweepResult, path: str | Path | None = None) -> Any:
    """Success rate against the uncertainty scale per method, with Wilson 95% error bars."""
    from synth.report.plot import subplots

    fig, ax = subplots(figsize=(5.5, 3.8))
    for j, m in enumerate(res.methods):
        xs, ys, lo, hi = [], [], [], []
        for s in res.scales:
            rows = res.by_method(m, s)
            if not rows:
                continue
            k = sum(int(r["success"]) for r in rows)
            a, b = wilson_interval(k, len(rows))
            xs.append(s + (j - 0.5) * 0.02 * max(res.scales))
            ys.append(k / len(rows))
            lo.append(max(0.0, k / len(rows) - a))
            hi.append(max(0.0, b - k / len(rows)))
        ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", capsize=3, label=m)
    ax.set_xlabel("uncertainty scale (1 = the file's [uncertainty] and start error)")
    ax.set_ylabel("success rate (Wilson 95%)")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"{res.source.name}: {res.partial_note() or f'{res.samples} samples'}", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig


def plot_margins(res: SweepResult, path: str | Path | None = None) -> Any:
    """Histograms of the smallest normal force over the run, the final error and the control steps."""
    from synth.report.plot import subplots

    fig, axes = subplots(3, figsize=(11, 3.4))
    keys = [("min_normal_force", "smallest normal force of a desired contact"),
            ("final_error", "final distance to the (last step's) goal"), ("control_steps", "control steps")]
    for m in res.methods:
        rows = res.by_method(m)
        for ax, (key, _) in zip(axes, keys, strict=True):
            v = [float(r[key]) for r in rows if key in r and not math.isnan(float(r[key]))]
            if v:
                ax.hist(v, bins=30, alpha=0.55, label=m)
    for ax, (_, label) in zip(axes, keys, strict=True):
        ax.set_xlabel(label, fontsize=8)
        ax.set_ylabel("samples")
        if ax.get_legend_handles_labels()[0]:       # nothing to label when no sample finished
            ax.legend(fontsize=8)
    if res.partial:
        fig.suptitle(f"{res.source.name}: {res.partial_note()}", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig


def summary_text(summary: dict[str, Any]) -> str:
    """A short table of the success rates."""
    lines = [f"{summary['source']}: {summary['samples']} samples, seed {summary['seed']}, "
             f"start error {summary['start_error']} ({summary.get('executor', '')})"]
    if summary.get("partial"):
        lines.append(f"  partial: {summary['samples_done']} of {summary['samples']} samples (interrupted)")
    head = f"  {'method':<12} {'scale':>6} {'n':>5} {'success':>8} {'rate':>7}  {'Wilson 95%':<16} reasons"
    lines.append(head)
    for m, d in summary["methods"].items():
        for name, st in [*d["by_scale"].items(), ("all", d["overall"])]:
            if not st["n"]:
                continue
            lo, hi = st["wilson95"]
            reasons = ", ".join(f"{k} {v}" for k, v in st["reasons"].items())
            lines.append(f"  {m:<12} {name:>6} {st['n']:>5} {st['successes']:>8} {st['rate']:>7.3f}  "
                         f"[{lo:.3f}, {hi:.3f}]   {reasons}")
    if "paired" in summary:
        p = summary["paired"]
        lines.append("  paired: " + ", ".join(f"{k} {v}" for k, v in p.items() if k != "methods"))
    return "\n".join(lines)
