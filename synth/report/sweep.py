"""The files and pictures of a sweep (``synth sweep --out``): the CSV and JSON summary, the success-rate and margin
plots, and the text summary of the terminal."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from synth.analysis.records import RECORDS
from synth.analysis.sweep import SweepResult, wilson_interval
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


def write_sweep(res: SweepResult, out: str | Path | OutputDir) -> dict[str, str]:
    """Write a sweep's ``samples.csv``, ``summary.json``, ``success_vs_uncertainty.png`` and ``margins.png``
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
    d.write_text(names["csv"], res.csv_text())
    with d.atomic(names["success_plot"]) as tmp:
        plot_success(res, tmp)
    with d.atomic(names["margins_plot"]) as tmp:
        plot_margins(res, tmp)
    s = res.summary()
    s["files"] = files
    d.write_text(names["summary"], json.dumps(s, indent=2, default=float) + "\n")
    return files
