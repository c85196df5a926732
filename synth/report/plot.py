"""Pictures: contact situations and simulated paths in the physical plane (matplotlib, without pyplot).

Imported lazily: ``import synth`` does not import matplotlib.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from synth.geometry.contact import contact_geometries
from synth.model.problem import Pose, Problem

if TYPE_CHECKING:
    from synth.analysis.simulation import SimulationResult


def subplots(ncols: int = 1, *, figsize: tuple[float, float], dpi: int = 110) -> tuple[Any, Any]:
    """A figure with ``ncols`` axes, built with ``matplotlib.figure.Figure``: no pyplot, so neither the
    session's backend nor pyplot's figure list is touched (the figure is freed with its last reference)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    return fig, fig.subplots(1, ncols) if ncols > 1 else fig.add_subplot()


def _draw_scene(ax: Any, problem: Problem) -> None:
    from matplotlib.patches import Polygon as MplPolygon

    for f in problem.fixed:
        ax.add_patch(MplPolygon(f.vertices, closed=True, facecolor="#bbbbbb", edgecolor="#444444", lw=1.0))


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


def draw_contact_situation(problem: Problem, path: str | Path | None = None, *, ax: Any = None,
                           pose: Pose | None = None) -> Any:
    """Polygons, contact points, normals and Coulomb cones at ``pose`` (default: the start).

    Saves to ``path`` (PNG or SVG) when given; returns the figure.
    """
    fig = None
    if ax is None:
        fig, ax = subplots(figsize=(5, 4))
    pose = problem.start if pose is None else pose
    _draw_scene(ax, problem)
    _draw_mobile(ax, problem, pose, facecolor="#9ecae1", edgecolor="#08519c", lw=1.2)
    _draw_mobile(ax, problem, problem.goal, facecolor="none", edgecolor="#31a354", lw=1.0, ls="--")
    L = 0.35 * problem.size
    for k, g in enumerate(contact_geometries(problem, pose)):
        c, n, t = g.c, g.n, g.t
        ax.plot(*c, "o", color="#d62728", ms=4)
        ax.annotate("", xy=c + L * n, xytext=c, arrowprops={"arrowstyle": "->", "color": "#d62728"})
        for s in (1, -1):
            e = n + s * g.mu * t
            e = e / np.linalg.norm(e)
            ax.plot([c[0], c[0] + L * e[0]], [c[1], c[1] + L * e[1]], color="#ff7f0e", lw=0.9)
        ax.text(*(c + 0.5 * L * n + 0.1 * L * t), f"{k}", color="#d62728", fontsize=8)
    ax.plot(pose.x, pose.y, "+", color="#08519c")
    _limits(ax, problem, [pose, problem.goal])
    ax.set_title(f"{problem.name}: start (blue), goal (green, dashed)", fontsize=9)
    if fig is not None and path is not None:
        fig.tight_layout()
        fig.savefig(path)
    return fig


def draw_simulation(problem: Problem, result: SimulationResult, path: str | Path | None = None, *,
                    ax: Any = None, n_poses: int = 8) -> Any:
    """Fixed polygons, the mobile polygon at poses along the path, the reference-point path and the
    contact forces. Saves to ``path`` (PNG or SVG) when given; returns the figure."""
    fig = None
    if ax is None:
        fig, ax = subplots(figsize=(6, 4.5))
    _draw_scene(ax, problem)
    steps = result.steps
    poses = [s.pose for s in steps] + [result.final_pose]
    idx = sorted(set(np.linspace(0, len(poses) - 1, min(n_poses, len(poses))).astype(int).tolist()))
    for j, i in enumerate(idx):
        a = 0.15 + 0.6 * j / max(1, len(idx) - 1)
        _draw_mobile(ax, problem, poses[i], facecolor=(0.2, 0.4, 0.8, a * 0.5), edgecolor=(0.03, 0.3, 0.6, a),
                     lw=0.8)
    _draw_mobile(ax, problem, problem.goal, facecolor="none", edgecolor="#31a354", lw=1.0, ls="--")
    xy = np.array([[p.x, p.y] for p in poses])
    ax.plot(xy[:, 0], xy[:, 1], "-", color="#08519c", lw=1.0)
    scale = 0.3 * problem.size / max(1e-300, max((max(s.lam_n, default=0.0) for s in steps), default=0.0) or 1.0)
    from synth.geometry.contact import contact_geometry

    for i in idx[:-1] if len(idx) > 1 else idx:
        if i >= len(steps):
            continue
        s = steps[i]
        for key, ln, lt in zip(s.contacts, s.lam_n, s.lam_t, strict=True):
            spec = next(c for c in _all_specs(problem, s.pose) if c.label() == key)
            g = contact_geometry(problem, spec, s.pose)
            f = ln * g.n + lt * g.t
            if float(np.linalg.norm(f)) > 0:
                ax.annotate("", xy=g.c + scale * f, xytext=g.c,
                            arrowprops={"arrowstyle": "->", "color": "#d62728", "lw": 1.0})
    _limits(ax, problem, poses + [problem.goal])
    ok = "reached the goal" if result.reached_goal else f"stopped: {result.reason}"
    ax.set_title(f"{problem.name} ({result.method}): {ok}, error {result.final_error:.2g}", fontsize=9)
    if fig is not None and path is not None:
        fig.tight_layout()
        fig.savefig(path)
    return fig


def draw_command_arrows(ax: Any, problem: Problem, commands: list[tuple[str, Any, str]], *,
                        pose: Pose | None = None) -> None:
    """Translational parts ``(v_x, v_y)`` of commands as arrows at the reference point (for ``synth compare``).

    ``commands`` lists ``(label, v, color)`` with ``v`` a velocity ``(v_x, v_y, v_q)``; all arrows
    share one scale (the longest is ``0.6 * size``) and the legend gives each ``v_q``.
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
        handles.append(Line2D([], [], color=color, lw=1.3, label=f"{label} (v_q {v[2] + 0.0:+.3g})"))
    ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.85)


def figure_png(fig: Any, *, dpi: int | None = None, tight: bool = False) -> bytes:
    """A one-axes figure as PNG bytes (no software metadata).

    Fixed margins by default (``tight=True``: ``tight_layout``, about twice as slow).
    """
    import io

    buf = io.BytesIO()
    if tight:
        fig.tight_layout()
    else:
        fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=0.92)
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def _all_specs(problem: Problem, pose: Pose) -> list[Any]:
    from synth.geometry.detect import detect_contacts

    return detect_contacts(problem.mobile, problem.fixed, pose, 10 * problem.tol, problem.mu, problem.rho)


__all__ = ["draw_command_arrows", "draw_contact_situation", "draw_simulation", "figure_png"]
