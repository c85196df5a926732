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
import io
import math
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synth.analysis.paired import paired_counts
from synth.analysis.plant import PlantSample, default_start_error, draw_plant
from synth.analysis.pool import Interrupted, process_pool
from synth.analysis.records import SampleRecords, SampleSpec, SecondPlant, sweep_header
from synth.analysis.simulation import SimulationResult, simulate_safely
from synth.analysis.task import TaskResult, run_task
from synth.analysis.threads import one_thread
from synth.checks import MAX_PROCESSES, check_count, check_number, show
from synth.errors import InputError, SynthError
from synth.io.outputs import atomic_write
from synth.io.progress import Progress
from synth.model.problem import Problem
from synth.model.task import Task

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
#: The robust QP's hold policy in a sweep (:class:`synth.commands.controller.Controller`): re-synthesized every this
#: many control steps and whenever the contact situation changes, its correction held in between (docs/sweep.md,
#: "Performance": the success rates of the policy against a new QP at every step).
RESYNTHESIZE = int(os.environ.get("SYNTH_SWEEP_RESYNTHESIZE", "10"))
#: Seconds to wait for a Dask scheduler to answer before giving up.
DASK_CONNECT_TIMEOUT = 5.0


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






def _min_normal_force(sims: Sequence[SimulationResult], desired: Sequence[set[str]]) -> float:
    best = math.inf
    for sim, keys in zip(sims, desired, strict=True):
        for s in sim.steps:
            for k, ln in zip(s.contacts, s.lam_n, strict=True):
                if k in keys:
                    best = min(best, ln)
    return best if math.isfinite(best) else math.nan


def _set_scales(sims: Sequence[SimulationResult]) -> dict[str, Any]:
    """Per sample: robust control steps, how many covered less than the whole uncertainty set, and the smallest
    fraction covered (None without robust steps; :mod:`synth.commands.degrade`)."""
    scales = [s.set_scale for sim in sims for s in sim.steps if s.set_scale is not None]
    hist = [0] * len(SET_SCALE_BINS)
    for x in scales:
        hist[0 if x <= 0.0 else 5 if x >= 1.0 else 1 + min(3, int(4.0 * x - 1e-12))] += 1
    return {"robust_steps": len(scales), "steps_below_full_set": sum(1 for x in scales if x < 1.0),
            "min_set_scale": min(scales) if scales else None, "set_scale_hist": ";".join(map(str, hist))}


#: Bins of the per-step fraction of the uncertainty set covered (``set_scale_hist``: counts of steps, ';'-joined):
#: the nominal QP, (0, 1/4], (1/4, 1/2], (1/2, 3/4], (3/4, 1), the whole set.
SET_SCALE_BINS = ("0 (nominal QP)", "(0, 0.25]", "(0.25, 0.5]", "(0.5, 0.75]", "(0.75, 1)", "1 (whole set)")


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
    with one_thread():  # one BLAS thread in every worker (local pool or Dask), synth.analysis.threads
        return _run_sample(spec)


def _run_sample(spec: SampleSpec) -> list[dict[str, Any]]:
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
        update, _ = _run_method(spec, ps, m)
        rows.append(dict(row0, method=m, **update))
    if spec.plant is not None:  # the same drawn world in a second plant (an engine, synth.engines.sweep)
        rows += spec.plant.rows(src, ps.plant, ps.goal_offsets, spec.methods, row0, spec.dt, GOAL_SLACK)
    return rows


def _run_method(spec: SampleSpec, ps: PlantSample, m: str) -> tuple[dict[str, Any], SimulationResult | TaskResult]:
    """Run method ``m`` in the sample's plant: the row's outcome fields, and the run itself."""
    src = spec.source
    if isinstance(src, Task):
        assert isinstance(ps.plant, Task)
        tr: TaskResult = run_task(src, m, plant=ps.plant, start=ps.plant.start, dt=spec.dt,
                                  resynthesize=RESYNTHESIZE, goal_slack=[GOAL_SLACK * d for d in ps.goal_offsets])
        sims = [s.simulation for s in tr.steps if s.simulation is not None]
        desired = [{c.label() for c in src.steps[s.index].contacts} for s in tr.steps if s.simulation is not None]
        last = sims[-1] if sims else None
        failed = tr.failed_step
        return {"success": int(tr.success), "reason": tr.reason, "message": "" if failed is None else failed.message,
                "steps_done": sum(1 for s in tr.steps if s.success), "control_steps": tr.control_steps,
                "final_error": math.nan if last is None else last.final_error,
                "min_normal_force": _min_normal_force(sims, desired), "max_penetration": tr.max_penetration,
                **_set_scales(sims)}, tr
    assert isinstance(ps.plant, Problem)
    sim = simulate_safely(src, m, plant=ps.plant, start=ps.plant.start,
                          goal_tol=1e-3 * src.size + GOAL_SLACK * ps.goal_offsets[0], dt=spec.dt,
                          uncertainty=src.uncertainty if m == "qp" else None, resynthesize=RESYNTHESIZE)
    return {"success": int(sim.reached_goal), "reason": sim.reason,
            "message": "" if sim.reached_goal else sim.message, "steps_done": int(sim.reached_goal),
            "control_steps": len(sim.steps), "final_error": sim.final_error,
            "min_normal_force": _min_normal_force([sim], [{c.label() for c in src.contacts}]),
            "max_penetration": sim.max_penetration, **_set_scales([sim])}, sim


def replay(spec: SampleSpec, method: str) -> tuple[PlantSample, SimulationResult | TaskResult]:
    """Run one sample's method again, exactly as the sweep did (same seed, same plant), keeping the whole run (to
    draw it); raises RuntimeError when the sample's plant is invalid."""
    ps = draw_plant(spec.source, np.random.default_rng(spec.seed), scale=spec.scale, start_error=spec.start_error)
    return ps, _run_method(spec, ps, method)[1]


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
            "control_steps": q("control_steps", (0.0, 0.05, 0.5, 0.95, 1.0)),
            "samples_below_full_set": sum(1 for r in rows if int(r.get("steps_below_full_set", 0)) > 0),
            "steps_below_full_set": sum(int(r.get("steps_below_full_set", 0)) for r in rows)}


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
    #: The control period of the runs [s] (None: the simulator's default).
    dt: float | None = None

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
            "uncertainty": None if u is None else u.to_dict(),
            "methods": {}, **self.meta}
        for m in self.methods:
            out["methods"][m] = {"overall": _stats(self.by_method(m)),
                                 "by_scale": {repr(s): _stats(self.by_method(m, s)) for s in self.scales}}
        pairs = [self.paired(a, b) for i, a in enumerate(self.methods) for b in self.methods[i + 1:]]
        if pairs:
            out["paired"] = pairs[0]  # the first two methods (the default: closed form against the robust QP)
            out["pairs"] = pairs
        return out

    def paired(self, a: str, b: str) -> dict[str, Any]:
        """The paired outcomes of methods ``a`` and ``b`` (:func:`synth.analysis.paired.paired_counts`): overall, with
        the exact McNemar p-value, and ``by_scale``."""
        def outcomes(m: str, scale: float | None = None) -> dict[int, int]:
            return {int(r["sample"]): int(r["success"]) for r in self.by_method(m, scale)}

        out = paired_counts(outcomes(a), outcomes(b), (a, b))
        out["by_scale"] = {repr(s): paired_counts(outcomes(a, s), outcomes(b, s), (a, b)) for s in self.scales}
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



def sample_specs(source: Problem | Task, samples: int, *, seed: int = 0, scales: Sequence[float] = DEFAULT_SCALES,
                 start_error: Sequence[float] | None = None, methods: Sequence[str] = METHODS,
                 dt: float | None = None, plant: SecondPlant | None = None) -> list[SampleSpec]:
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












def sweep(source: Problem | Task, samples: int, *, seed: int = 0, workers: int | None = None,
          scheduler: str | None = None, scales: Sequence[float] = DEFAULT_SCALES,
          start_error: Sequence[float] | None = None, methods: Sequence[str] = METHODS, dt: float | None = None,
          progress: bool = False, records: str | Path | None = None, resume: bool = False,
          plant: SecondPlant | None = None) -> SweepResult:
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
    plant : SecondPlant, optional
        A second plant every sample also runs each method in, beside synth's rigid model:
        ``synth.engines.sweep.engine_plant("mujoco")`` (or ``"drake"``) gives rows of method ``"<method>@<engine>"``.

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
    if plant is not None and not callable(getattr(plant, "rows", None)):
        raise InputError(f"plant = {show(plant)}; valid: None (the rigid model only) or a second plant such as "
                         "synth.engines.sweep.engine_plant('mujoco')")
    methods_out = tuple(methods) + (() if plant is None else plant.labels(tuple(methods)))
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
                      resumed, dt)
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






