"""Running the report over many problems: a process pool that survives Ctrl-C (the finished problems are written,
marked partial), progress lines, and the files (``index.html``, ``report.md``, ``report.json``, ``img/``) written
atomically with a manifest."""

from __future__ import annotations

import functools
import os
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from synth.io.outputs import OutputDir

from synth.io.serialize import dumps
from synth.report.analyze import analyze_problem
from synth.report.content import document
from synth.report.document import TITLE, Para
from synth.report.markdown import render_markdown
from synth.report.results import LABELS, SIM_METHODS, ProblemReport, Report, image_file, slugify


def _progress_line(rep: ProblemReport, done: int, total: int) -> str:
    if rep.load_error is not None:
        what = f"error: {rep.load_error.short()}"
    elif rep.internal_error is not None:
        what = "INTERNAL ERROR (traceback in the report)"
    else:
        parts = []
        for m in SIM_METHODS:
            s = rep.sims.get(m)
            parts.append(f"{m} " + ("error" if s is None or s.error else ("goal" if s.reached_goal else s.reason)))
        errs = [LABELS[c.method] for c in (rep.closed_form, rep.qp, rep.literal) if c.error is not None]
        if errs:
            parts.append("command errors: " + ", ".join(errs))
        what = "; ".join(parts)
    return f"[{done}/{total}] {rep.name}: {what} ({rep.seconds:.1f} s)"


def _default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_all(paths: Sequence[str], *, jobs: int | None = None, solver: str | None = None, images: bool = True,
            progress: bool = True, engine: str | None = None) -> tuple[list[ProblemReport], int]:
    """Analyse every problem (in ``jobs`` worker processes) in input order; one stderr line each.

    A Ctrl-C stops the workers at once and raises :class:`synth.analysis.pool.Interrupted` whose
    ``result`` is ``(finished problems in input order, jobs)``.
    """
    from synth.analysis.pool import Interrupted, deferred_sigint, process_pool

    paths = [str(p) for p in paths]
    n = len(paths)
    jobs = min(_default_jobs() if jobs is None else max(1, jobs), max(1, n))
    out: list[ProblemReport | None] = [None] * n

    def report(rep: ProblemReport, done: int) -> None:
        if progress:
            print(_progress_line(rep, done, n), file=sys.stderr, flush=True)

    try:
        if jobs <= 1:
            for i, p in enumerate(paths):
                rep = analyze_problem(p, i, solver=solver, images=images, engine=engine)
                with deferred_sigint():     # kept and reported, or neither
                    out[i] = rep
                    report(rep, i + 1)
        else:
            import multiprocessing as mp

            # fork: no re-import in the workers, and `python -m synth` has no __main__ guard for spawn.
            method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
            with process_pool(jobs, mp.get_context(method)) as pool:
                call = functools.partial(_analyze_indexed, solver=solver, images=images, engine=engine)
                for done, ((i, p), fut) in enumerate(pool.imap_unordered(call, enumerate(paths)), 1):
                    try:
                        rep = fut.result()
                    except Exception:  # noqa: BLE001 - a crashed worker: report it for that problem
                        stem = Path(p).stem
                        rep = ProblemReport(i, p, f"{i + 1:02d}-{slugify(stem)}", stem,
                                            internal_error=traceback.format_exc())
                    with deferred_sigint():
                        out[i] = rep
                        report(rep, done)
    except KeyboardInterrupt:
        kept = [r for r in out if r is not None]
        raise Interrupted((kept, jobs), len(kept), n, "problems") from None
    return [r for r in out if r is not None], jobs


def _analyze_indexed(item: tuple[int, str], *, solver: str | None, images: bool,
                     engine: str | None = None) -> ProblemReport:
    """:func:`analyze_problem` of ``(index, path)`` (for the pool)."""
    i, p = item
    return analyze_problem(p, i, solver=solver, images=images, engine=engine)


def build_report(paths: Sequence[str], out_dir: str | Path | OutputDir, *, jobs: int | None = None,
                 solver: str | None = None, progress: bool = True, engine: str | None = None) -> Report:
    """Analyse ``paths`` and write ``index.html``, ``report.md``, ``report.json`` and ``img/*.png``
    into ``out_dir`` (see :func:`write_report`); ``engine``: also cross-check every command on that engine
    (:mod:`synth.report.engine`).

    Returns the :class:`Report` (``files`` names what was written). On Ctrl-C the problems that
    finished are written as a report marked partial, then :class:`synth.analysis.pool.Interrupted` is
    raised with that :class:`Report` as its ``result``.
    """
    from synth.analysis.pool import Interrupted
    from synth.io.outputs import OutputDir

    out = out_dir if isinstance(out_dir, OutputDir) else OutputDir(out_dir, "compare")
    t0 = time.perf_counter()
    stopped: Interrupted | None = None
    try:
        reps, used = run_all(paths, jobs=jobs, solver=solver, progress=progress, engine=engine)
    except Interrupted as exc:
        stopped = exc
        reps, used = exc.result
    report = Report(reps, 0.0, used, total=len(paths))
    report.seconds = time.perf_counter() - t0
    write_report(report, out)
    if stopped is not None:
        raise Interrupted(report, len(reps), len(paths), "problems")
    return report


def write_report(report: Report, out_dir: str | Path | OutputDir) -> dict[str, Path]:
    """Write the HTML page, the Markdown twin with its pictures, and the JSON numbers, each file
    atomically; a partial report says so in its title, first paragraph and JSON (``partial``).

    ``out_dir`` is a path (the previous report's files there are removed first) or an
    :class:`synth.io.outputs.OutputDir`.
    """
    from synth.io.outputs import OutputDir
    from synth.report.html import render_html

    out = out_dir if isinstance(out_dir, OutputDir) else OutputDir(out_dir, "compare")
    for p in report.problems:
        for name, png in p.images.items():
            out.write_bytes(f"img/{image_file(p, name)}", png)
    doc = document(report)
    title = TITLE
    if report.partial:
        note = report.partial_note()
        title = f"{TITLE} ({note})"
        doc.insert(0, Para(f"{note}: the run was interrupted; the problems not analysed are missing.", "error"))
    files = {"html": out.write_text("index.html", render_html(doc, title=title)),
             "markdown": out.write_text("report.md", render_markdown(doc, title=title)),
             "json": out.write_text("report.json", dumps(report_document(report), indent=1) + "\n")}
    report.files = files
    return files




def _error(e: Any) -> Any:
    return None if e is None else {"kind": e.kind, "message": e.message}


def _command_json(c: Any) -> dict[str, Any]:
    """One method's command in ``report.json``: the document of ``synth command --json`` (method, vectors, twists,
    ``predicted.{status, solutions}``, margins, guaranteed) and how its motion compares with the desired one."""
    if c.error is not None:
        return {"method": c.method, "error": c.error.short(), "guaranteed": False}
    d = dict(c.document) or {"method": c.method}
    d["desired_ok"] = c.desired_ok
    d["deviation"] = c.deviation
    d["motion_vs_desired"] = [{"deviation": s.deviation, "angle_rad": s.angle, "speed_ratio": s.speed_ratio}
                              for s in c.solutions]
    if c.margins_error is not None:
        d["margins_error"] = c.margins_error.short()
    return d


def _sim_json(s: Any) -> dict[str, Any]:
    if s.error is not None:
        return {"method": s.method, "error": s.error.short(), "reached_goal": False, "robust": s.robust}
    return {**s.document, "robust": s.robust, "final_error_relative": s.final_error_relative,
            "wall_time_s": s.seconds}


def report_document(report: Report) -> dict[str, Any]:
    """The ``report`` document (``report.json``, ``synth compare --json``; ``docs/output-format.md``): per problem
    its setup, each method's command with its forward outcome and margins (the same object as ``synth command
    --json``), each closed-loop run (as ``synth simulate --json``), the comparisons and the pictures' files."""
    from synth.io.serialize import document

    probs = []
    for p in report.problems:
        d: dict[str, Any] = {"index": p.index, "path": p.path, "slug": p.slug, "name": p.name,
                             "load_error": _error(p.load_error), "error": _error(p.error),
                             "internal_error": p.internal_error}
        if p.load_error is None:
            dq, rq = p.qp_difference()
            dl, rl = p.literal_difference()
            ld, lr = p.literal_deviation()
            d.update({
                "units": p.units or None, "contacts": p.contact_specs, "rho": p.rho, "damping": p.damping,
                "damping_isotropic": p.isotropic_damping,
                "start": dict(zip(("x", "y", "phi_rad"), p.start, strict=True)) if p.start else None,
                "goal": dict(zip(("x", "y", "phi_rad"), p.goal, strict=True)) if p.goal else None,
                "size": p.size, "command": p.command or None, "uncertainty": p.uncertainty,
                "desired": {"v_t": p.desired_v_t, "modes": p.desired_modes, "error": _error(p.desired_error)},
                "commands": {c.method: _command_json(c) for c in (p.closed_form, p.qp, p.max_margin, p.literal)},
                "qp_nominal_v_c": p.qp_nominal_v_c, "qp_nominal_error": _error(p.qp_nominal_error),
                "sims": {m: _sim_json(s) for m, s in p.sims.items()},
                "comparison": {"qp_vs_closed_form": {"abs": dq, "rel": rq},
                               "paper_literal_vs_closed_form": {"abs": dl, "rel": rl},
                               "paper_literal_motion_vs_v_t": {"abs": ld, "rel": lr}}})
        d["images"] = {k: f"img/{image_file(p, k)}" for k in p.images}
        d["image_errors"] = dict(p.image_errors)
        d["engine"] = p.engine
        d["wall_time_s"] = p.seconds
        probs.append(d)
    total = len(report.problems) if report.total is None else report.total
    return document("report", {"partial": report.partial, "problems_total": total, "wall_time_s": report.seconds,
                               "jobs": report.jobs, "problems": probs})
