"""What the comparison report (``synth compare``) needs from an engine: a "MuJoCo agrees" cell per command and a
picture of synth's path and the engine's drawn over each other.

The report calls, per problem and only when :func:`synth.engines.available` says the engine is there:

- :func:`engine_comparison` (picklable result, so it can run in the report's worker processes): both commands'
  cross-checks (open loop and closed loop) on the engine;
- :func:`agrees_cell` for the summary column of each command;
- :func:`draw_paths` for the problem's section (synth's closed-loop path from its :class:`synth.SimulationResult`
  and the engine's from the comparison).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from synth.model.problem import Pose, Problem

METHODS = ("closed-form", "qp")


@dataclass
class EngineComparison:
    """Per method: the cross-check's JSON document (``runs[method]``, :meth:`CrossCheck.to_dict`) and the engine's
    closed-loop path ``paths[method]`` as ``(t, x, y, phi)`` rows; ``errors[method]`` when synth had no command."""

    engine: str
    engine_version: str
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)
    paths: dict[str, list[tuple[float, float, float, float]]] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0


def engine_comparison(problem: Problem, engine: str = "mujoco", methods: tuple[str, ...] = METHODS
                      ) -> EngineComparison:
    """Cross-check both commands of ``problem`` on ``engine``, open and closed loop."""
    import time

    from synth.engines import version
    from synth.engines.crosscheck import crosscheck
    from synth.errors import SynthError

    t0 = time.perf_counter()
    out = EngineComparison(engine, version(engine))
    for m in methods:
        try:
            r = crosscheck(problem, m, "closed", engine)
        except SynthError as exc:
            out.errors[m] = str(exc)
            continue
        out.runs[m] = r.to_dict()
        assert r.closed_loop is not None
        out.paths[m] = list(r.closed_loop.path)
    out.seconds = time.perf_counter() - t0
    return out


def agrees_cell(comp: EngineComparison, method: str) -> tuple[str, bool | None, str]:
    """The summary cell of ``method``: ``(text, ok, tooltip)``; ``ok`` None when there was no run.

    ``✓`` when the open loop agrees (an ambiguous prediction: the engine took one of its branches) and the closed
    loop reaches the goal whenever synth's own simulation does; the text gives the angle [deg] and speed ratio.
    """
    if method in comp.errors:
        return ("-", None, comp.errors[method])
    r = comp.runs.get(method)
    if r is None:
        return ("-", None, "not run")
    o, c = r["open_loop"], r["closed_loop"]
    ok = bool(r["agree"])
    angle = "-" if o["angle_deg"] is None else f"{o['angle_deg']:.2f}\u00b0"
    ratio = "-" if o["speed_ratio"] is None else f"{o['speed_ratio']:.4f}"
    mark = "\u2713" if ok else "\u2717"
    text = f"{mark} {angle}, {ratio}"
    if o["status"] == "ambiguous":
        text += f", branch {o['branch']}/{len(o['branches'])}"
    tip = (f"{comp.engine} {comp.engine_version}: {o['note']}; modes {', '.join(o['modes_engine'])} (synth "
           f"{', '.join(o['modes_predicted'])}); closed loop {c['reason']}, final error {c['final_error']:.3g} "
           f"(synth's simulation {'reaches' if c['synth_reached_goal'] else 'does not reach'} the goal)")
    return (text, ok, tip)


def draw_paths(problem: Problem, comp: EngineComparison, rigid: dict[str, Any], ax: Any = None) -> Any:
    """The fixed polygons, and per method synth's closed-loop path (``rigid[method]``, a
    :class:`synth.SimulationResult`) and the engine's (dashed), with the mobile polygon at both ends. Returns the
    figure (None when ``ax`` is given)."""
    from matplotlib.patches import Polygon as MplPolygon

    from synth.report.plot import subplots

    fig = None
    if ax is None:
        fig, ax = subplots(figsize=(6, 4.5))
    for f in problem.fixed:
        ax.add_patch(MplPolygon(f.vertices, closed=True, facecolor="#bbbbbb", edgecolor="#444444", lw=1.0))
    colors = {"closed-form": "#08519c", "qp": "#d94801"}
    ends: list[Pose] = [problem.start, problem.goal]
    for m in METHODS:
        c = colors[m]
        sim = rigid.get(m)
        if sim is not None:
            poses = [s.pose for s in sim.steps] + [sim.final_pose]
            ax.plot([p.x for p in poses], [p.y for p in poses], "-", color=c, lw=1.2, label=f"{m}: synth")
            ends.append(sim.final_pose)
        path = comp.paths.get(m)
        if path:
            ax.plot([r[1] for r in path], [r[2] for r in path], "--", color=c, lw=1.2, label=f"{m}: {comp.engine}")
            ends.append(Pose(path[-1][1], path[-1][2], path[-1][3]))
    for pose, style in ((problem.start, {"edgecolor": "#3182bd"}), (problem.goal, {"edgecolor": "#31a354",
                                                                                     "ls": "--"})):
        v = problem.mobile.transformed(pose.x, pose.y, pose.phi)
        ax.add_patch(MplPolygon(v, closed=True, facecolor="none", lw=1.0, **style))
    import numpy as np

    pts = np.vstack([problem.mobile.transformed(p.x, p.y, p.phi) for p in ends])
    pad = 0.6 * problem.size
    ax.set_xlim(pts[:, 0].min() - pad, pts[:, 0].max() + pad)
    ax.set_ylim(pts[:, 1].min() - pad, pts[:, 1].max() + pad)
    ax.set_aspect("equal")
    L = str(problem.units.of("length"))
    ax.set_xlabel(f"x [{L}] in {{W}}")
    ax.set_ylabel(f"y [{L}] in {{W}}")
    ax.legend(fontsize=7, title="path of {T}'s origin")
    ax.set_title(f"{problem.name}: synth's closed loop (solid) and {comp.engine} {comp.engine_version}'s (dashed)",
                 fontsize=8)
    if fig is not None:
        from synth.report.plot import add_caption

        fig.tight_layout()
        add_caption(fig, "Closed-loop paths of the reference point: synth's rigid, quasi-static simulation (solid) "
                         f"and {comp.engine} {comp.engine_version} (dashed: inertia, compliant contact), per command; "
                         "the mobile polygon at the start (blue) and the goal (green, dashed).")
    return fig
