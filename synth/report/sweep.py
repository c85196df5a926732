"""The files and pictures of a sweep (``synth sweep --out``): the CSV and JSON summary, the success-rate, margin and
set-scale plots, the self-contained ``report.html``, and the text summary of the terminal."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from synth.analysis.records import RECORDS
from synth.analysis.sweep import SET_SCALE_BINS, SweepResult, wilson_interval
from synth.io.outputs import OutputDir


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
    for p in summary.get("pairs", []):
        lines += paired_lines(p)
    return "\n".join(lines)


def paired_lines(p: dict[str, Any]) -> list[str]:
    """The paired table of two methods (same plants) with the exact McNemar p-value, overall and per scale."""
    a, b = p["methods"]
    out = [f"  paired, {a} vs {b} (same plants; exact McNemar p on the discordant samples):",
           f"  {'scale':>8} {'n':>5} {'both':>6} {'only ' + a:>{len(a) + 6}} {'only ' + b:>{len(b) + 6}} "
           f"{'neither':>8} {'McNemar p':>10}"]
    for name, t in [*p.get("by_scale", {}).items(), ("all", p)]:
        if not t["n"]:
            continue
        out.append(f"  {name:>8} {t['n']:>5} {t['both']:>6} {t['only ' + a]:>{len(a) + 6}} "
                   f"{t['only ' + b]:>{len(b) + 6}} {t['neither']:>8} {t['mcnemar_p']:>10.3g}")
    return out


def plot_set_scales(res: SweepResult, path: str | Path | None = None) -> Any:
    """How much of the uncertainty set the robust commands covered: control steps per bin of the set's fraction
    (:data:`synth.analysis.sweep.SET_SCALE_BINS`), over every sample, per method with robust steps."""
    from synth.report.plot import subplots

    fig, ax = subplots(figsize=(6.5, 3.4))
    drawn = False
    for j, m in enumerate(res.methods):
        hist = [0] * len(SET_SCALE_BINS)
        for r in res.by_method(m):
            for i, c in enumerate(str(r.get("set_scale_hist") or "").split(";") if r.get("set_scale_hist") else []):
                hist[i] += int(c)
        if not any(hist):
            continue
        xs = [i + 0.4 * (j - 0.5) for i in range(len(hist))]
        ax.bar(xs, hist, width=0.38, label=f"{m} ({sum(hist)} robust steps)")
        drawn = True
    ax.set_xticks(range(len(SET_SCALE_BINS)), SET_SCALE_BINS, fontsize=7)
    ax.set_xlabel("fraction of the uncertainty set the step's command was synthesized for")
    ax.set_ylabel("control steps")
    if drawn:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no robust steps", transform=ax.transAxes, ha="center", va="center", color="#666")
    ax.set_title(f"{res.source.name}: graceful degradation of the robust QP", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig


def _failed_examples(res: SweepResult, n: int = 3) -> list[tuple[str, dict[str, Any]]]:
    """Up to ``n`` failed runs to draw, those where only that method failed first, then the others. Only runs on
    synth's rigid model are drawn (they are replayed); an engine's rows (``"qp@mujoco"``) are not."""
    from synth.analysis.sweep import METHODS

    ok = {(int(r["sample"]), r["method"]): int(r["success"]) for r in res.rows}
    fails = [r for r in res.rows if not int(r["success"]) and r.get("reason") != "invalid-plant"
             and r["method"] in METHODS]

    def only(r: dict[str, Any]) -> bool:
        return all(ok.get((int(r["sample"]), m), 0) for m in res.methods if m != r["method"])

    fails.sort(key=lambda r: (not only(r), int(r["sample"])))
    return [(r["method"], r) for r in fails[:n]]


def sweep_report(res: SweepResult, pngs: dict[str, bytes] | None = None) -> str:
    """The self-contained HTML page of a sweep: success against scale, reasons, the paired table with McNemar
    p-values, the set-scale distribution and three failed runs drawn.

    ``pngs``: the success and set-scale plots already rendered (:func:`write_sweep` renders each figure once, for
    its file and for the page), by file name; drawn here when absent."""
    from synth.analysis.sweep import METHODS, replay, sample_specs
    from synth.model.task import Task
    from synth.report.document import Block, Cell, Figure, Figures, Heading, Para, Table
    from synth.report.format import num
    from synth.report.html import render_html
    from synth.report.plot import draw_simulation, figure_png

    s = res.summary()
    title = f"synth sweep: {res.source.name}" + (f" ({res.partial_note()})" if res.partial else "")
    u = s["uncertainty"]
    blocks: list[Block] = [
        Para(f"{s['samples_done']} of {s['samples']} samples of {s['source']} (seed {s['seed']}), scales "
             f"{', '.join(num(x, 'g') for x in res.scales)} of the uncertainty set "
             f"(mu {u['mu'] if u else None}, normal angle +-{u['normal_angle_rad'] if u else 0} rad, position "
             f"+-{u['position'] if u else 0}) and of the start error {list(res.start_error)}. Every sample draws one "
             "perturbed plant and runs every method in it, so the outcomes are paired.", "lead"),
        Heading(2, "Success against uncertainty", "success"),
        Figures([Figure(_png(pngs, "success_vs_uncertainty.png", plot_success, res), "success_vs_uncertainty.png",
                        "success rate per method and scale, with Wilson 95% intervals")])]
    rows = []
    for m, d in s["methods"].items():
        for name, st in [*d["by_scale"].items(), ("all", d["overall"])]:
            if not st["n"]:
                continue
            lo, hi = st["wilson95"]
            rows.append([Cell(m), Cell(name, "num"), Cell(str(st["n"]), "num"), Cell(str(st["successes"]), "num"),
                         Cell(f"{st['rate']:.3f}", "num"), Cell(f"[{lo:.3f}, {hi:.3f}]", "num"),
                         Cell(", ".join(f"{k} {v}" for k, v in st["reasons"].items())),
                         Cell(str(st.get("samples_below_full_set", 0)), "num")])
    blocks += [Heading(2, "Rates and reasons", "rates"),
               Table(["method", "scale", "n", "successes", "rate", "Wilson 95%", "reasons", "samples below the set"],
                     rows, cls="cmp"),
               Para("reasons: why each run stopped (goal: success; jammed: the object stopped moving; lost-contact, "
                    "ill-posed: no command, step-limit). 'samples below the set': samples in which the robust QP "
                    "covered less than the whole uncertainty set at some step (graceful degradation).", "note")]
    for p in s.get("pairs", []):
        a, b = p["methods"]
        prow = []
        for name, t in [*p["by_scale"].items(), ("all", p)]:
            if not t["n"]:
                continue
            prow.append([Cell(name, "num"), Cell(str(t["n"]), "num"), Cell(str(t["both"]), "num"),
                         Cell(str(t[f"only {a}"]), "num"), Cell(str(t[f"only {b}"]), "num"),
                         Cell(str(t["neither"]), "num"),
                         Cell(f"{t['mcnemar_p']:.3g}", "num ok" if t["mcnemar_p"] < 0.01 else "num")])
        blocks += [Heading(2, f"Paired: {a} against {b}", f"paired-{a}-{b}"),
                   Table(["scale", "n", "both succeed", f"only {a} succeeds", f"only {b} succeeds", "neither",
                          "McNemar p"], prow, cls="cmp"),
                   Para("Only the discordant samples (one method succeeds, the other fails, on the same plant) carry "
                        "evidence; the exact McNemar p-value is the two-sided binomial test of their split at 1/2.",
                        "note")]
    blocks += [Heading(2, "How much of the set the robust commands covered", "set-scale"),
               Figures([Figure(_png(pngs, "set_scale.png", plot_set_scales, res), "set_scale.png",
                               "control steps per fraction of the uncertainty set their robust command was "
                               "synthesized for (1: the whole set; 0: the nominal QP)")])]
    examples = _failed_examples(res)
    figs = []
    rigid = tuple(m for m in res.methods if m in METHODS)  # an engine's rows are not replayed (_failed_examples)
    specs = {sp.index: sp for sp in sample_specs(res.source, res.samples, seed=res.seed, scales=res.scales,
                                                 start_error=res.start_error, methods=rigid, dt=res.dt)}
    for m, r in examples:
        try:
            ps, run = replay(specs[int(r["sample"])], m)
        except RuntimeError:
            continue
        if isinstance(res.source, Task):
            plant = ps.plant.step_problem(len(ps.plant.steps) - 1)  # type: ignore[union-attr]
            sim = run.trajectory()  # type: ignore[union-attr]
        else:
            plant, sim = ps.plant, run
        fig = draw_simulation(plant, sim)
        why = str(r["message"])[:160]
        figs.append(Figure(figure_png(fig), f"failed-{r['sample']}-{m}.png",
                           f"sample {r['sample']} (scale {r['scale']}), {m}: {r['reason']} - {why}"))
    blocks.append(Heading(2, "Failed runs", "failed"))
    blocks += [Figures(figs)] if figs else [Para("no run failed", "note")]
    return render_html(blocks, title=title)


def _png(pngs: dict[str, bytes] | None, name: str, plot: Any, res: SweepResult) -> bytes:
    """The PNG of plot ``name``: from ``pngs`` when rendered already, else drawn by ``plot(res)``."""
    from synth.report.plot import figure_png

    return pngs[name] if pngs and name in pngs else figure_png(plot(res))


def write_sweep(res: SweepResult, out: str | Path | OutputDir) -> dict[str, str]:
    """Write a sweep's ``samples.csv``, ``summary.json``, ``success_vs_uncertainty.png``, ``margins.png``,
    ``set_scale.png`` and the self-contained ``report.html`` into directory ``out`` (each atomically); returns their
    paths.

    ``out`` is a path or a :class:`synth.io.outputs.OutputDir` (a path: the previous sweep's files
    there are removed first, apart from its records ``samples.jsonl``).
    """
    d = out if isinstance(out, OutputDir) else OutputDir(out, "sweep", keep=(RECORDS,))
    names = {"csv": "samples.csv", "summary": "summary.json", "success_plot": "success_vs_uncertainty.png",
             "margins_plot": "margins.png", "set_scale_plot": "set_scale.png", "report": "report.html"}
    files = {k: str(d.root / v) for k, v in names.items()}
    if RECORDS in d.files:
        files = {"records": str(d.root / RECORDS), **files}
    from synth.report.plot import figure_png

    d.write_text(names["csv"], res.csv_text())
    pngs = {names[k]: figure_png(plot(res)) for k, plot in (("success_plot", plot_success),
                                                            ("margins_plot", plot_margins),
                                                            ("set_scale_plot", plot_set_scales))}
    for name, png in pngs.items():
        d.write_bytes(name, png)
    d.write_text(names["report"], sweep_report(res, pngs))
    s = res.summary()
    s["files"] = files
    d.write_text(names["summary"], json.dumps(s, indent=2, default=float) + "\n")
    return files
