"""An animation of a closed-loop run (``synth simulate --animate``): the object moving among the fixed polygons with
its contact forces, through matplotlib's animation writers (GIF with Pillow, which comes with matplotlib; MP4 with
ffmpeg when it is installed)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from synth.errors import InputError
from synth.model.problem import Problem
from synth.report.plot import (
    CONTACT_COLORS,
    FIXED,
    GOAL,
    LABEL_NOTE,
    MOBILE,
    MOBILE_EDGE,
    _all_specs,
    _axes_labels,
    _legend,
    _limits,
    add_caption,
    subplots,
    units_of,
)

if TYPE_CHECKING:
    from synth.analysis.simulation import SimulationResult

#: The animation formats and the matplotlib writer of each.
WRITERS = {"gif": "pillow", "mp4": "ffmpeg"}
#: Most frames of an animation (the steps are subsampled beyond it).
MAX_FRAMES = 150


def writer_available(fmt: str) -> bool:
    """Whether matplotlib can write ``fmt`` (``"gif"`` or ``"mp4"``) here."""
    from matplotlib import animation

    return fmt in WRITERS and bool(animation.writers.is_available(WRITERS[fmt]))


def check_writer(fmt: str) -> None:
    """Raise :class:`InputError` with what to install when ``fmt`` cannot be written here."""
    if fmt not in WRITERS:
        raise InputError(f"--animate {fmt!r}: valid formats are {', '.join(WRITERS)}")
    if writer_available(fmt):
        return
    other = next(f for f in WRITERS if f != fmt)
    alt = f"; --animate {other} works here" if writer_available(other) else ""
    need = ("Pillow (pip install pillow; it comes with matplotlib)" if fmt == "gif"
            else "ffmpeg (apt-get install ffmpeg)")
    raise InputError(f"--animate {fmt}: matplotlib's {WRITERS[fmt]} writer is not available: install {need}{alt}")


def animate_simulation(problem: Problem, result: SimulationResult, path: str | Path, *, fmt: str = "gif",
                       fps: int = 15) -> Path:
    """Write the run as an animation (``fmt``: ``"gif"`` or ``"mp4"``) to ``path``: per frame the object at its
    pose, the path so far, the goal and the contact forces (arrows, one color per contact). Returns ``path``."""
    from matplotlib import animation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.patches import Polygon as MplPolygon

    from synth.geometry.contact import contact_geometry

    check_writer(fmt)
    steps = result.steps
    if not steps:
        raise InputError("the run has no control step to animate")
    fig, ax = subplots(figsize=(8.0, 4.8), dpi=90)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.09, right=0.62, top=0.9, bottom=0.12)
    for f in problem.fixed:
        ax.add_patch(MplPolygon(f.vertices, closed=True, facecolor=FIXED, edgecolor="#444444", lw=1.0))
    ax.add_patch(MplPolygon(problem.mobile.transformed(problem.goal.x, problem.goal.y, problem.goal.phi),
                            closed=True, facecolor="none", edgecolor=GOAL, lw=1.0, ls="--"))
    poses = [s.pose for s in steps]
    body = MplPolygon(problem.mobile.transformed(poses[0].x, poses[0].y, poses[0].phi), closed=True,
                      facecolor=MOBILE, edgecolor=MOBILE_EDGE, lw=1.2)
    ax.add_patch(body)
    (trail,) = ax.plot([], [], "-", color=MOBILE_EDGE, lw=1.0)
    _limits(ax, problem, poses + [result.final_pose, problem.goal])
    _axes_labels(ax, problem)
    clock = ax.set_title("", fontsize=9)
    biggest = max((max((abs(v) for v in (*s.lam_n, *s.lam_t)), default=0.0) for s in steps), default=0.0) or 1.0
    scale = 0.3 * problem.size / biggest
    labels = list(dict.fromkeys(k for s in steps for k in s.contacts))
    color = {k: CONTACT_COLORS[i % len(CONTACT_COLORS)] for i, k in enumerate(labels)}
    frames = sorted(set(np.linspace(0, len(steps) - 1, min(MAX_FRAMES, len(steps))).astype(int).tolist()))
    arrows: list[Any] = []
    L, F = units_of(problem, "length"), units_of(problem, "force")
    _legend(ax, [Patch(facecolor=FIXED, edgecolor="#444444", label="fixed objects"),
                 Patch(facecolor=MOBILE, edgecolor=MOBILE_EDGE, label="mobile object"),
                 Patch(facecolor="none", edgecolor=GOAL, ls="--", label="goal pose"),
                 Line2D([], [], color=MOBILE_EDGE, label="path of {T}"),
                 *[Line2D([], [], color=c, marker=">", ms=4, label=f"contact force at {k}") for k, c in color.items()]],
            title=f"force scale: {biggest:.3g} [{F}] drawn {0.3 * problem.size:.3g} [{L}] long")
    add_caption(fig, f"{problem.name}, {result.method}: {result.reason}. {LABEL_NOTE}.", width=110)

    def update(i: int) -> list[Any]:
        s = steps[i]
        body.set_xy(problem.mobile.transformed(s.pose.x, s.pose.y, s.pose.phi))
        trail.set_data([p.x for p in poses[: i + 1]], [p.y for p in poses[: i + 1]])
        for a in arrows:
            a.remove()
        arrows.clear()
        found = {c.label(): c for c in _all_specs(problem, s.pose)}
        for key, ln, lt in zip(s.contacts, s.lam_n, s.lam_t, strict=True):
            spec = found.get(key)
            if spec is None:
                continue
            g = contact_geometry(problem, spec, s.pose)
            f = ln * g.n + lt * g.t
            arrows.append(ax.annotate("", xy=g.c + scale * f, xytext=g.c,
                                      arrowprops={"arrowstyle": "->", "color": color[key], "lw": 1.4}))
        clock.set_text(f"{problem.name} ({result.method}): t = {s.t:.3g} s, step {i} of {len(steps)}; "
                       + (", ".join(f"{k} {m}" for k, m in zip(s.contacts, s.modes, strict=True)) or "free"))
        return [body, trail, clock, *arrows]

    anim = animation.FuncAnimation(fig, update, frames=frames, blit=False, repeat=False)
    writer = animation.PillowWriter(fps=fps) if fmt == "gif" else animation.FFMpegWriter(fps=fps)
    anim.save(str(path), writer=writer)
    return Path(path)


__all__ = ["WRITERS", "animate_simulation", "check_writer", "writer_available"]
