"""Time plots of a closed-loop run: commanded against actual velocity, the contact forces per contact, and each
contact's mode, against time (matplotlib, without pyplot; every axes has a legend and units, the figure a caption).

The velocities are those a robot sees: the translational velocity ``(v_x, v_y)`` of the reference point {T} in
{W} [length/s] and the angular velocity ``omega = v_q / rho`` [rad/s] (:mod:`synth.model.units`). Each control step
holds its command, motion and forces until the next one, so the curves are steps.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from synth.model.problem import Problem
from synth.report.plot import CONTACT_COLORS, LABEL_NOTE, add_caption, subplots, units_of

if TYPE_CHECKING:
    from synth.analysis.simulation import SimulationResult

#: A color per contact mode.
MODE_COLORS = {"separate": "#cccccc", "stick": "#2ca02c", "slide+": "#ff7f0e", "slide-": "#9467bd"}


def contact_series(result: SimulationResult) -> dict[str, dict[str, Any]]:
    """Per contact label (in order of first appearance): ``lam_n``, ``lam_t`` (arrays over the steps, ``nan`` where
    the contact is not active) and ``modes`` (a list, ``""`` where not active)."""
    n = len(result.steps)
    out: dict[str, dict[str, Any]] = {}
    for i, s in enumerate(result.steps):
        for key, m, ln, lt in zip(s.contacts, s.modes, s.lam_n, s.lam_t, strict=True):
            d = out.setdefault(key, {"lam_n": np.full(n, math.nan), "lam_t": np.full(n, math.nan),
                                     "modes": [""] * n})
            d["lam_n"][i], d["lam_t"][i], d["modes"][i] = ln, lt, m
    return out


def _steps_xy(t: Any, y: Any, t_end: float) -> tuple[Any, Any]:
    """Step curves: each value held until the next time, the last one until ``t_end``."""
    return np.append(t, t_end), np.append(y, y[-1] if len(y) else math.nan)


def draw_time_plots(problem: Problem, result: SimulationResult, path: str | Path | None = None, *,
                    caption: str | None = None) -> Any:
    """Four stacked axes against time [s]: the translational velocity (commanded dashed, actual solid), the angular
    velocity, the normal and tangential force of each contact, and each contact's mode. Saves to ``path`` when
    given; returns the figure."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, axes = subplots(1, nrows=4, figsize=(9.0, 8.6), sharex=True)
    fig.subplots_adjust(left=0.1, right=0.7, top=0.95, hspace=0.28)
    steps = result.steps
    L, F = units_of(problem, "length"), units_of(problem, "force")
    t = np.array([s.t for s in steps])
    vc = np.array([s.v_c for s in steps]).reshape(-1, 3)
    vo = np.array([s.v_o for s in steps]).reshape(-1, 3)
    dt_last = (t[-1] - t[-2]) if len(t) > 1 else 0.0
    t_end = float(t[-1] + dt_last) if len(t) else 0.0
    marker = "o" if len(t) < 3 else None  # a run of one or two steps is a point or two, not a line
    ax_v, ax_w, ax_f, ax_m = axes
    for j, (name, col) in enumerate((("v_x", "#1f77b4"), ("v_y", "#ff7f0e"))):
        ax_v.plot(*_steps_xy(t, vc[:, j], t_end), ls="--", color=col, lw=1.0, drawstyle="steps-post",
                  marker=marker, label=f"{name} commanded")
        ax_v.plot(*_steps_xy(t, vo[:, j], t_end), ls="-", color=col, lw=1.2, drawstyle="steps-post",
                  marker=marker, label=f"{name} actual")
    ax_v.set_ylabel(f"velocity [{L}/s]")
    ax_v.set_title(f"{problem.name} ({result.method}): commanded vs actual motion of the reference point {{T}}",
                   fontsize=9)
    ax_w.plot(*_steps_xy(t, vc[:, 2] / problem.rho, t_end), ls="--", color="#2ca02c", lw=1.0,
              drawstyle="steps-post", marker=marker, label="\u03c9 commanded")
    ax_w.plot(*_steps_xy(t, vo[:, 2] / problem.rho, t_end), ls="-", color="#2ca02c", lw=1.2, drawstyle="steps-post",
              marker=marker, label="\u03c9 actual")
    ax_w.set_ylabel("angular velocity [rad/s]")
    series = contact_series(result)
    for k, (key, d) in enumerate(series.items()):
        col = CONTACT_COLORS[k % len(CONTACT_COLORS)]
        ax_f.plot(*_steps_xy(t, d["lam_n"], t_end), color=col, lw=1.2, drawstyle="steps-post", marker=marker,
                  label=f"\u03bb_n {key} (normal)")
        ax_f.plot(*_steps_xy(t, d["lam_t"], t_end), color=col, lw=1.0, ls=":", drawstyle="steps-post",
                  marker=marker, label=f"\u03bb_t {key} (tangential)")
    ax_f.axhline(0.0, color="#888888", lw=0.5)
    ax_f.set_ylabel(f"contact force [{F}]")
    keys = list(series)
    for row, key in enumerate(keys):
        modes = series[key]["modes"]
        ends = np.append(t[1:], t_end) if len(t) else np.array([])
        for i, m in enumerate(modes):
            if m:
                width = max(ends[i] - t[i], 0.01 * max(t_end, 1e-9), 1e-9)  # a one-step run still shows a bar
                ax_m.broken_barh([(t[i], width)], (row - 0.35, 0.7), facecolors=MODE_COLORS.get(m, "k"))
    ax_m.set_yticks(range(len(keys)), keys, fontsize=7)
    ax_m.set_ylim(-0.6, max(0.6, len(keys) - 0.4))
    ax_m.set_ylabel("contact mode")
    ax_m.set_xlabel("time [s]")
    legends = [(ax_v, None, None), (ax_w, None, None),
               (ax_f, None, "per contact label"),
               (ax_m, [Patch(facecolor=c, label=m) for m, c in MODE_COLORS.items()], "mode")]
    for ax, handles, title in legends:
        if handles is None:
            handles = ax.get_legend_handles_labels()[0] or [Line2D([], [], color="none", label="no contact")]
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                  title=title, title_fontsize=7)
        ax.grid(alpha=0.3)
    text = (f"Each control step holds its command (dashed) until the next; the actual motion (solid) is the forward "
            f"model's. \u03c9 = v_q / \u03c1 with \u03c1 = {problem.rho:.4g} {L}. Forces: \u03bb_n pushes the object "
            f"away from the fixed object, \u03bb_t acts along the contact tangent t = (n_y, -n_x). "
            f"Stopped: {result.reason}. ")
    if caption:
        text += caption + " "
    add_caption(fig, text + LABEL_NOTE + ".")
    if path is not None:
        fig.savefig(path)
    return fig


__all__ = ["MODE_COLORS", "contact_series", "draw_time_plots"]
