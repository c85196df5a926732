"""Pictures of contact situations and simulated paths in the physical plane (matplotlib, without pyplot).

Every picture explains itself: axis labels with units, a legend of what is drawn (the contact labels explained in
it, :data:`LABEL_NOTE`) and, when the function owns the figure, a caption under it (:func:`caption_of` reads it
back). Time plots are in :mod:`synth.report.timeplot`, animations in :mod:`synth.report.animate`.

Imported lazily: ``import synth`` does not import matplotlib.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from synth.geometry.contact import contact_geometries
from synth.model.problem import Pose, Problem

if TYPE_CHECKING:
    from synth.analysis.simulation import SimulationResult

#: How a contact label reads, for legends and captions (``ContactSpec.label``).
LABEL_NOTE = ("contact label 'B v0|f0.e2': type (B: a mobile vertex on a fixed edge, A: a mobile edge on a fixed "
              "vertex), the mobile feature (v vertex, e edge, and its index), then after '|' the fixed polygon f0 "
              "and its feature")
#: Colors: fixed objects, the mobile object, the goal, contact forces and normals, cone edges.
FIXED, MOBILE, MOBILE_EDGE, GOAL, FORCE, CONE = "#bbbbbb", "#9ecae1", "#08519c", "#31a354", "#d62728", "#ff7f0e"
#: One color per contact label in a picture (cycled).
CONTACT_COLORS = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")


def subplots(ncols: int = 1, *, figsize: tuple[float, float], dpi: int = 110, nrows: int = 1,
             sharex: bool = False) -> tuple[Any, Any]:
    """A figure with ``nrows x ncols`` axes, built with ``matplotlib.figure.Figure``: no pyplot, so neither the
    session's backend nor pyplot's figure list is touched (the figure is freed with its last reference)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    if ncols == 1 and nrows == 1:
        return fig, fig.add_subplot()
    return fig, fig.subplots(nrows, ncols, sharex=sharex)


def add_caption(fig: Any, text: str, *, width: int = 120) -> None:
    """Write ``text`` under the axes (wrapped to ``width`` characters) and make room for it; :func:`caption_of`
    reads it back."""
    lines = textwrap.wrap(text, width)
    h_in = fig.get_figheight()
    need = (0.16 * len(lines) + 0.55) / h_in  # [fraction of the height]: the lines and the x-axis label
    fig.subplots_adjust(bottom=max(fig.subplotpars.bottom, need))
    fig.text(0.01, 0.01, "\n".join(lines), ha="left", va="bottom", fontsize=7, color="#333333", gid="caption")


def caption_of(fig: Any) -> str:
    """The caption :func:`add_caption` wrote ("" when there is none)."""
    return " ".join(t.get_text().replace("\n", " ") for t in fig.texts if t.get_gid() == "caption")


def units_of(problem: Problem, quantity: str) -> str:
    """The unit of ``quantity`` in ``problem`` (``synth.model.units.Units.of``)."""
    return str(problem.units.of(quantity))


def _axes_labels(ax: Any, problem: Problem) -> None:
    L = units_of(problem, "length")
    ax.set_xlabel(f"x [{L}] in {{W}}")
    ax.set_ylabel(f"y [{L}] in {{W}}")


def _draw_scene(ax: Any, problem: Problem) -> None:
    from matplotlib.patches import Polygon as MplPolygon

    for f in problem.fixed:
        ax.add_patch(MplPolygon(f.vertices, closed=True, facecolor=FIXED, edgecolor="#444444", lw=1.0))


def _draw_mobile(ax: Any, problem: Problem, pose: Pose, **kw: Any) -> None:
    from matplotlib.patches import Polygon as MplPolygon

    v = problem.mobile.transformed(pose.x, pose.y, pose.phi)
    ax.add_patch(MplPolygon(v, closed=True, **kw))


def _limits(ax: Any, problem: Problem, poses: list[Pose]) -> None:
    pts = [problem.mobile.transformed(p.x, p.y, p.phi) for p in poses]
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.6 * problem.size
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")


def _legend(ax: Any, handles: list[Any], title: str | None = None) -> None:
    """The legend beside the axes (outside, so that it hides nothing), merged with the one already there."""
    handles = list(getattr(ax, "_synth_handles", [])) + handles
    ax._synth_handles = handles
    leg = ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                    framealpha=0.9, title=title, title_fontsize=7)
    leg.set_gid("synth-legend")


def _scene_figure(width: float = 8.6, height: float = 4.6) -> tuple[Any, Any]:
    fig, ax = subplots(figsize=(width, height))
    fig.subplots_adjust(left=0.09, right=0.6, top=0.92, bottom=0.12)
    return fig, ax


def _scene_handles() -> list[Any]:
    from matplotlib.patches import Patch

    return [Patch(facecolor=FIXED, edgecolor="#444444", label="fixed objects"),
            Patch(facecolor=MOBILE, edgecolor=MOBILE_EDGE, label="mobile object"),
            Patch(facecolor="none", edgecolor=GOAL, ls="--", label="goal pose")]


def draw_contact_situation(problem: Problem, path: str | Path | None = None, *, ax: Any = None,
                           pose: Pose | None = None) -> Any:
    """Polygons, contact points, normals and Coulomb cones at ``pose`` (default: the start), with a legend and axis
    units; a caption when the figure is made here. Saves to ``path`` (PNG or SVG) when given; returns the figure."""
    from matplotlib.lines import Line2D

    fig = None
    if ax is None:
        fig, ax = _scene_figure()
    pose = problem.start if pose is None else pose
    _draw_scene(ax, problem)
    _draw_mobile(ax, problem, pose, facecolor=MOBILE, edgecolor=MOBILE_EDGE, lw=1.2)
    _draw_mobile(ax, problem, problem.goal, facecolor="none", edgecolor=GOAL, lw=1.0, ls="--")
    L = 0.35 * problem.size
    for k, (spec, g) in enumerate(zip(problem.contacts, contact_geometries(problem, pose), strict=True)):
        c, n, t = g.c, g.n, g.t
        ax.plot(*c, "o", color=FORCE, ms=4)
        ax.annotate("", xy=c + L * n, xytext=c, arrowprops={"arrowstyle": "->", "color": FORCE})
        for s in (1, -1):
            e = n + s * g.mu * t
            e = e / np.linalg.norm(e)
            ax.plot([c[0], c[0] + L * e[0]], [c[1], c[1] + L * e[1]], color=CONE, lw=0.9)
        ax.text(*(c + 0.5 * L * n + 0.1 * L * t), f"[{k}] {spec.label()}", color=FORCE, fontsize=7)
    ax.plot(pose.x, pose.y, "+", color=MOBILE_EDGE)
    _limits(ax, problem, [pose, problem.goal])
    _axes_labels(ax, problem)
    ax.set_title(f"{problem.name}: the contact situation at the start", fontsize=9)
    _legend(ax, [*_scene_handles(),
                 Line2D([], [], color=FORCE, marker="o", ms=4, label="contact point and normal n"),
                 Line2D([], [], color=CONE, label="friction cone edges (n \u00b1 \u03bc t)"),
                 Line2D([], [], color=MOBILE_EDGE, marker="+", ls="", label="reference point {T}")])
    if fig is not None:
        mu = ", ".join(f"[{k}] {c.label()} \u03bc {c.mu:g}" for k, c in enumerate(problem.contacts)) or "none"
        add_caption(fig, f"Contacts: {mu}. The friction cone is where the environment can push at each contact "
                    f"point. {LABEL_NOTE}.")
        if path is not None:
            fig.savefig(path)
    return fig


def draw_simulation(problem: Problem, result: SimulationResult, path: str | Path | None = None, *,
                    ax: Any = None, n_poses: int = 8, caption: str | None = None, title: str | None = None) -> Any:
    """Fixed polygons, the mobile polygon at poses along the path (darker later), the reference point's path and
    the contact forces on the object, with a legend (one force color per contact label), axis units and a caption
    (``caption`` is added to it, e.g. the stop condition of each task step). ``title`` replaces the default title
    and the caption's first sentence (how the run ended), e.g. for a task, whose steps end by their own stop
    conditions rather than at one goal. Saves to ``path`` when given; returns the figure."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from synth.geometry.contact import contact_geometry

    fig = None
    if ax is None:
        fig, ax = _scene_figure(8.6, 4.8)
    _draw_scene(ax, problem)
    steps = result.steps
    poses = [s.pose for s in steps] + [result.final_pose]
    idx = sorted(set(np.linspace(0, len(poses) - 1, min(n_poses, len(poses))).astype(int).tolist()))
    for j, i in enumerate(idx):
        a = 0.15 + 0.6 * j / max(1, len(idx) - 1)
        _draw_mobile(ax, problem, poses[i], facecolor=(0.2, 0.4, 0.8, a * 0.5), edgecolor=(0.03, 0.3, 0.6, a),
                     lw=0.8)
    _draw_mobile(ax, problem, problem.goal, facecolor="none", edgecolor=GOAL, lw=1.0, ls="--")
    xy = np.array([[p.x, p.y] for p in poses])
    ax.plot(xy[:, 0], xy[:, 1], "-", color=MOBILE_EDGE, lw=1.0)
    biggest = max((max((abs(v) for v in (*s.lam_n, *s.lam_t)), default=0.0) for s in steps), default=0.0)
    scale = 0.3 * problem.size / (biggest or 1.0)
    colors: dict[str, str] = {}
    specs: dict[str, Any] = {}
    for i in idx[:-1] if len(idx) > 1 else idx:
        if i >= len(steps):
            continue
        s = steps[i]
        found = {c.label(): c for c in _all_specs(problem, s.pose)}
        for key, ln, lt in zip(s.contacts, s.lam_n, s.lam_t, strict=True):
            spec = found.get(key) or specs.get(key)
            if spec is None:
                continue
            specs[key] = spec
            g = contact_geometry(problem, spec, s.pose)
            f = ln * g.n + lt * g.t
            if float(np.linalg.norm(f)) > 0:
                col = colors.setdefault(key, CONTACT_COLORS[len(colors) % len(CONTACT_COLORS)])
                ax.annotate("", xy=g.c + scale * f, xytext=g.c, arrowprops={"arrowstyle": "->", "color": col,
                                                                             "lw": 1.0})
    _limits(ax, problem, poses + [problem.goal])
    _axes_labels(ax, problem)
    ok = "reached the goal" if result.reached_goal else f"stopped: {result.reason}"
    L = units_of(problem, "length")
    default = f"{problem.name} ({result.method}): {ok}, final error {result.final_error:.2g} [{L}]"
    ax.set_title("\n".join(textwrap.wrap(title, 90)) if title else default, fontsize=9)
    F = units_of(problem, "force")
    handles = [*_scene_handles()[:1],
               Patch(facecolor=(0.2, 0.4, 0.8, 0.4), edgecolor=MOBILE_EDGE,
                     label="mobile object along the path (darker later)"),
               *_scene_handles()[2:],
               Line2D([], [], color=MOBILE_EDGE, label="path of the reference point {T}")]
    handles += [Line2D([], [], color=c, marker=">", ms=4, label=f"contact force at {k} (normal + friction)")
                for k, c in colors.items()]
    _legend(ax, handles, title=f"force scale: {biggest:.3g} [{F}] drawn {0.3 * problem.size:.3g} [{L}] long" if colors
            else None)
    if fig is not None:
        text = (f"{title}. " if title else f"The run ({result.method}) ended with {result.reason}: {result.message}. ")
        text += f"{len(steps)} control steps, simulated time {steps[-1].t if steps else 0.0:.3g} s. "
        if caption:
            text += caption + " "
        add_caption(fig, text + (LABEL_NOTE + "." if colors else ""))
        if path is not None:
            fig.savefig(path)
    return fig


def draw_command_arrows(ax: Any, problem: Problem, commands: list[tuple[str, Any, str]], *,
                        pose: Pose | None = None) -> None:
    """Translational parts ``(v_x, v_y)`` of commands as arrows at the reference point (for ``synth compare``).

    ``commands`` lists ``(label, v, color)`` with ``v`` a velocity ``(v_x, v_y, v_q)``; all arrows
    share one scale (the longest is ``0.6 * size``) and the legend gives each ``omega = v_q / rho`` [rad/s].
    """
    from matplotlib.lines import Line2D

    pose = problem.start if pose is None else pose
    vs = [np.asarray(v, dtype=float) for _, v, _ in commands]
    longest = max((float(np.linalg.norm(v[:2])) for v in vs), default=0.0)
    if longest <= 0:
        return
    scale = 0.6 * problem.size / longest
    handles = []
    for (label, _, color), v in zip(commands, vs, strict=True):
        tip = (pose.x + scale * v[0], pose.y + scale * v[1])
        ax.annotate("", xy=tip, xytext=(pose.x, pose.y),
                    arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.3, "shrinkA": 0, "shrinkB": 0})
        handles.append(Line2D([], [], color=color, lw=1.3,
                              label=f"{label} (\u03c9 {v[2] / problem.rho + 0.0:+.3g} rad/s)"))
    _legend(ax, handles)


def figure_png(fig: Any, *, dpi: int | None = None, tight: bool = False) -> bytes:
    """A figure as PNG bytes (no software metadata), with the margins its drawing function chose
    (``tight=True``: ``tight_layout`` first)."""
    import io

    buf = io.BytesIO()
    if tight:
        fig.tight_layout()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def _all_specs(problem: Problem, pose: Pose) -> list[Any]:
    from synth.geometry.detect import detect_contacts

    return detect_contacts(problem.mobile, problem.fixed, pose, 10 * problem.tol, problem.mu, problem.rho)


__all__ = ["LABEL_NOTE", "add_caption", "caption_of", "draw_command_arrows", "draw_contact_situation",
           "draw_simulation", "figure_png"]
