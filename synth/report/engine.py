"""The comparison report's engine cross-check: a "MuJoCo agrees" cell per command in the summary and, per problem,
synth's closed-loop paths and the engine's drawn over each other (:mod:`synth.engines.report` computes both).

An engine runs only when asked (``synth compare --engine mujoco|drake``; ``auto``, the default, is MuJoCo when it
is installed) and installed; otherwise the report has no engine columns and says nothing about engines.
"""

from __future__ import annotations

from typing import Any

from synth.report.document import Block, Cell, Figure, Figures, Heading, Para, Table
from synth.report.results import LABELS, ProblemReport, image_file

#: ``engine`` values of :func:`resolve_engine`.
CHOICES = ("auto", "none", "mujoco", "drake")


def resolve_engine(engine: str | None) -> str | None:
    """The engine the report runs: ``None``/``"none"`` none, ``"auto"`` MuJoCo when installed, else the name
    (:class:`synth.engines.EngineUnavailable` with the ``pip install`` to run when it is not installed)."""
    from synth.engines import available, require

    if engine is None or engine == "none":
        return None
    if engine == "auto":
        return "mujoco" if available("mujoco") else None
    require(engine)  # raises with the pip install when absent
    return engine


def engine_info(problem: Any, results: dict[str, Any], engine: str) -> tuple[dict[str, Any], bytes | None]:
    """Both commands of ``problem`` cross-checked on ``engine`` (open and closed loop) as the report's plain data
    ``{"engine", "engine_version", "cells": {method: {"text", "ok", "title"}}, "wall_time_s"}``, and the PNG of
    the two paths (None when no run had a path); ``results``: synth's closed-loop runs by method."""
    from synth.engines.report import METHODS, agrees_cell, draw_paths, engine_comparison
    from synth.report.plot import figure_png

    comp = engine_comparison(problem, engine)
    cells = {}
    for m in METHODS:
        text, ok, tip = agrees_cell(comp, m)
        cells[m] = {"text": text, "ok": ok, "title": tip}
    info = {"engine": comp.engine, "engine_version": comp.engine_version, "cells": cells,
            "wall_time_s": comp.seconds}
    png = None
    if comp.paths:
        png = figure_png(draw_paths(problem, comp, {m: r for m, r in results.items() if r is not None}))
    return info, png


def engine_name(report_problems: list[ProblemReport]) -> str | None:
    """The engine of the report's cross-checks (None when none ran)."""
    for p in report_problems:
        if p.engine is not None:
            return str(p.engine["engine"])
    return None


def summary_cells(p: ProblemReport, methods: tuple[str, ...]) -> list[Cell]:
    """The summary's engine cells of ``p``, one per method: a check mark only when the engine agreed (modes,
    angle <= 0.5 deg, speed within 2 %) and reached the goal whenever synth's own simulation did."""
    out = []
    for m in methods:
        c = None if p.engine is None else p.engine["cells"].get(m)
        if c is None:
            out.append(Cell("-", "", "not run", f"engine_{m}"))
            continue
        cls = "" if c["ok"] is None else ("ok" if c["ok"] else "bad")
        out.append(Cell(c["text"], cls, c["title"], f"engine_{m}"))
    return out


def section_blocks(p: ProblemReport) -> list[Block]:
    """The problem section's engine part: the agreement per command and the paths picture."""
    if p.engine is None:
        return []
    e = p.engine
    name = f"{e['engine']} {e['engine_version']}"
    rows = [[Cell(LABELS.get(m, m)), Cell(c["text"], "" if c["ok"] is None else ("ok" if c["ok"] else "bad"),
                                           c["title"]), Cell(c["title"], "wrap")] for m, c in e["cells"].items()]
    blocks: list[Block] = [Heading(3, f"On {name}"),
                           Para(f"The same commands run on {name} (inertia, compliant contact), open loop (mean "
                                "velocity over the first 5 % of the motion against synth's prediction) and closed "
                                f"loop (synth re-plans from the engine's pose), in {e['wall_time_s']:.2f} s."),
                           Table(["command", "agrees (angle, speed ratio)", "details"], rows, cls="cmp")]
    if "engine-paths" in p.images:
        blocks.append(Figures([Figure(p.images["engine-paths"], f"img/{image_file(p, 'engine-paths')}",
                                      f"closed-loop paths of the reference point: synth's rigid simulation (solid) "
                                      f"and {name} (dashed), per command; start (blue) and goal (green, dashed) "
                                      "poses")]))
    return blocks
