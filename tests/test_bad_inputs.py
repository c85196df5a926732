"""Bad input never gives a traceback, a hang or a silently wrong answer.

Three corpora, each item a test:

- ``BAD_CALLS``: bad arguments to every public function and class of ``synth.__all__``; each raises a
  :class:`synth.SynthError` (an :class:`synth.InputError` or :class:`synth.ProblemFileError` for bad
  input, so also a ``ValueError``) whose message names what is wrong.
- the files of ``tests/bad_problems/`` and ``tests/bad_tasks/`` (each says in its first comment line what
  is wrong), run through the command line.
- ``BAD_INVOCATIONS``: bad command lines.

A command-line case must exit 1 (bad input) or 2 (usage), print one ``error:`` line naming the file or the
option, no traceback, within 10 s (a subprocess timeout: a hang guard, not a speed test).
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import synth
from synth import (
    CommandSpec,
    ContactSpec,
    InputError,
    Polygon,
    Pose,
    ProblemFileError,
    SynthError,
    Uncertainty,
    basic_contact,
    c_edge_section,
    c_edge_tangent,
    closed_form_command,
    contact_geometries,
    contact_geometry,
    contact_state,
    detect_contacts,
    load_problem,
    make_problem,
    margins,
    predict,
    simulate,
    synthesize,
)

ROOT = Path(__file__).resolve().parent.parent
BOX = ROOT / "problems" / "box-on-table.toml"
PEG = ROOT / "problems" / "peg-in-hole-two-contacts.toml"
TASK = ROOT / "tasks" / "peg-in-hole-chamfer.toml"
TIMEOUT = 10.0

# ---------------------------------------------------------------- the library API


@cache
def box() -> synth.Problem:
    return load_problem(BOX)


@cache
def peg() -> synth.Problem:
    return load_problem(PEG)


def box_data(**changes: Any) -> dict[str, Any]:
    """The box-on-table problem as data, with top-level ``changes``."""
    import tomllib

    with open(BOX, "rb") as fh:
        data = tomllib.load(fh)
    data.update(changes)
    return data


def geoms() -> list[synth.ContactGeometry]:
    return contact_geometries(peg())


SQ = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
NAN = math.nan
ORIGIN = Pose(0.0, 0.25, 0.0)

#: (id, call, regex the message must match). Every call must raise a SynthError.
BAD_CALLS: list[tuple[str, Callable[[], Any], str]] = [
    # loading
    ("load_problem-not-a-path", lambda: load_problem(123), r"path"),
    ("load_problem-none", lambda: load_problem(None), r"path"),
    ("load_problem-missing", lambda: load_problem(ROOT / "no-such.toml"), r"file not found"),
    ("load_problem-directory", lambda: load_problem(ROOT / "problems"), r"not a regular file"),
    ("make_problem-not-a-table", lambda: make_problem([1, 2]), r"must be a table"),
    ("write_problem-not-a-problem", lambda: synth.write_problem(None, ROOT / "x.toml"), r"problem must be a Problem"),
    ("write_problem-path-not-a-path", lambda: synth.write_problem(load_problem(B), 5), r"path must be a file path"),
    ("write_problem-no-such-directory",
     lambda: synth.write_problem(load_problem(B), ROOT / "no-such-dir" / "x.toml"), r"no-such-dir does not exist"),
    ("write_problem-a-directory", lambda: synth.write_problem(load_problem(B), ROOT / "problems"), r"is a directory"),
    ("make_problem-empty", lambda: make_problem({}), r"mu: is missing"),
    ("make_problem-path-not-str", lambda: make_problem(box_data(), path=5), r"path must be a string"),
    ("make_problem-mu-huge-int", lambda: make_problem(box_data(mu=10**400)), r"mu = an integer of 401 digits"),
    ("make_problem-mu-1e308", lambda: make_problem(box_data(mu=1e308)), r"mu = 1e\+308 is out of range"),
    ("make_problem-damping-1e308", lambda: make_problem(box_data(damping=1e308)), r"damping = 1e\+308 is out of"),
    ("make_problem-damping-1e-308", lambda: make_problem(box_data(damping=1e-308)), r"damping = 1e-308 is out"),
    ("make_problem-goal-1e308", lambda: make_problem(box_data(goal={"x": 1e308, "y": 0.25})), r"goal\.x = 1e\+308"),
    ("make_problem-command-tiny", lambda: make_problem(box_data(command={"speed": 1e-308, "push": 1e-308})),
     r"command\.speed = 1e-308 is out of range"),
    # Pose
    ("Pose.from_generalized-rho-0", lambda: Pose.from_generalized(np.zeros(3), 0.0), r"rho = 0\.0 is out of range"),
    ("Pose.from_generalized-rho-negative", lambda: Pose.from_generalized(np.zeros(3), -1.0), r"rho = -1\.0"),
    ("Pose.from_generalized-rho-nan", lambda: Pose.from_generalized(np.zeros(3), NAN), r"rho = nan must be finite"),
    ("Pose.from_generalized-rho-str", lambda: Pose.from_generalized(np.zeros(3), "1"), r"rho must be a number"),
    ("Pose.from_generalized-short", lambda: Pose.from_generalized([0.0, 0.0], 1.0), r"shape \(3,\)"),
    ("Pose.from_generalized-long", lambda: Pose.from_generalized([0.0] * 4, 1.0), r"shape \(3,\)"),
    ("Pose.from_generalized-text", lambda: Pose.from_generalized("abc", 1.0), r"must be 3 numbers"),
    ("Pose.from_generalized-nan", lambda: Pose.from_generalized([0.0, NAN, 0.0], 1.0), r"must be finite"),
    ("Pose.from_generalized-tiny-rho", lambda: Pose.from_generalized([0.0, 0.0, 1e300], 1e-300), r"not finite"),
    ("Pose.generalized-rho-0", lambda: Pose(0.0, 0.0, 1.0).generalized(0.0), r"rho = 0\.0 is out of range"),
    ("Pose.generalized-rho-inf", lambda: Pose(0.0, 0.0, 1.0).generalized(math.inf), r"rho = inf must be finite"),
    # Polygon
    ("Polygon-two-vertices", lambda: Polygon(np.array([[0.0, 0.0], [1.0, 0.0]])), r"n >= 3"),
    ("Polygon-3d-vertices", lambda: Polygon(np.zeros((4, 3))), r"shape \(4, 3\)"),
    ("Polygon-text", lambda: Polygon("abc"), r"vertex array"),
    ("Polygon-ragged", lambda: Polygon([[0.0, 0.0], [1.0], [0.0, 1.0]]), r"vertex array"),
    ("Polygon-nan", lambda: Polygon(np.array([[0.0, 0.0], [1.0, 0.0], [NAN, 1.0]])), r"finite"),
    ("Polygon-inf", lambda: Polygon(np.array([[0.0, 0.0], [1.0, 0.0], [math.inf, 1.0]])), r"finite"),
    ("Polygon.edge-out-of-range", lambda: Polygon(np.array(SQ)).edge(4), r"k = 4 is out of range: valid 0\.\.3"),
    ("Polygon.edge-negative", lambda: Polygon(np.array(SQ)).edge(-1), r"k = -1 is out of range"),
    ("Polygon.edge-float", lambda: Polygon(np.array(SQ)).edge(1.5), r"k must be an integer"),
    ("Polygon.edge_normal-out-of-range", lambda: Polygon(np.array(SQ)).edge_normal(9), r"k = 9 is out of range"),
    ("Polygon.transformed-nan", lambda: Polygon(np.array(SQ)).transformed(0.0, 0.0, NAN), r"phi = nan"),
    ("Polygon.transformed-text", lambda: Polygon(np.array(SQ)).transformed("a", 0.0, 0.0), r"x must be a number"),
    ("Polygon.segment_bounds-negative", lambda: Polygon(np.array(SQ)).segment_bounds(-1.0), r"tol = -1\.0"),
    # ContactSpec, CommandSpec, Uncertainty
    ("ContactSpec-type-C", lambda: ContactSpec("C", 0, 0, 2, 0.3), r"type = 'C'; valid: 'A'"),
    ("ContactSpec-type-lowercase", lambda: ContactSpec("b", 0, 0, 2, 0.3), r"type = 'b'"),
    ("ContactSpec-negative-index", lambda: ContactSpec("B", -1, 0, 2, 0.3), r"mobile_index must be an integer"),
    ("ContactSpec-float-index", lambda: ContactSpec("B", 0, 0.0, 2, 0.3), r"fixed must be an integer index"),
    ("ContactSpec-mu-negative", lambda: ContactSpec("B", 0, 0, 2, -0.3), r"mu = -0\.3 must be a finite"),
    ("ContactSpec-mu-nan", lambda: ContactSpec("B", 0, 0, 2, NAN), r"mu = nan"),
    ("CommandSpec-speed-zero", lambda: CommandSpec(0.0, 1.0), r"speed = 0\.0 is out of range"),
    ("CommandSpec-push-inf", lambda: CommandSpec(1.0, math.inf), r"push = inf must be finite"),
    ("CommandSpec-beta-short", lambda: CommandSpec(1.0, 1.0, (1.0,)), r"beta must be two numbers"),
    ("CommandSpec-beta-negative", lambda: CommandSpec(1.0, 1.0, (1.0, -1.0)), r"beta\[1\] = -1\.0"),
    ("Uncertainty-mu-reversed", lambda: Uncertainty((0.4, 0.2)), r"reversed"),
    ("Uncertainty-mu-scalar", lambda: Uncertainty(0.3), r"interval"),
    ("Uncertainty-angle-negative", lambda: Uncertainty(None, -0.1), r"normal_angle = -0\.1"),
    ("Uncertainty-position-nan", lambda: Uncertainty(None, 0.0, NAN), r"position = nan"),
    ("Uncertainty.scaled-negative", lambda: Uncertainty((0.2, 0.4)).scaled(-1.0, 0.3), r"scale s = -1\.0"),
    # Problem
    ("Problem.with_contacts-not-specs", lambda: box().with_contacts(("B0",)), r"contacts\[0\] must be a ContactSpec"),
    ("Problem.with_contacts-bad-index", lambda: box().with_contacts((ContactSpec("B", 9, 0, 2, 0.3),)),
     r"mobile_index = 9 is out of range"),
    # geometry
    ("basic_contact-rho-0", lambda: basic_contact(box().mobile, box().fixed[0], "B", 0, 2, ORIGIN, 0.0, 0.3),
     r"rho = 0\.0 is out of range"),
    ("basic_contact-kind-C", lambda: basic_contact(box().mobile, box().fixed[0], "C", 0, 2, ORIGIN, 0.5, 0.3),
     r"kind = 'C'; valid: 'A' \(mobile edge against fixed vertex\), 'B'"),
    ("basic_contact-mobile-index", lambda: basic_contact(box().mobile, box().fixed[0], "B", 4, 2, ORIGIN, 0.5, 0.3),
     r"mobile_index = 4 is out of range: valid 0\.\.3"),
    ("basic_contact-fixed-index", lambda: basic_contact(box().mobile, box().fixed[0], "A", 0, -1, ORIGIN, 0.5, 0.3),
     r"fixed_index = -1 is out of range"),
    ("basic_contact-pose-nan", lambda: basic_contact(box().mobile, box().fixed[0], "B", 0, 2, Pose(NAN, 0, 0), 0.5,
                                                      0.3), r"pose\.x = nan"),
    ("basic_contact-pose-tuple", lambda: basic_contact(box().mobile, box().fixed[0], "B", 0, 2, (0, 0, 0), 0.5, 0.3),
     r"pose must be a Pose"),
    ("basic_contact-mu-negative", lambda: basic_contact(box().mobile, box().fixed[0], "B", 0, 2, ORIGIN, 0.5, -1.0),
     r"mu = -1\.0 is out of range"),
    ("basic_contact-mobile-not-polygon", lambda: basic_contact(SQ, box().fixed[0], "B", 0, 2, ORIGIN, 0.5, 0.3),
     r"mobile must be a Polygon"),
    ("contact_geometry-fixed-out-of-range", lambda: contact_geometry(box(), ContactSpec("B", 0, 3, 2, 0.3)),
     r"fixed = 3 is out of range: valid 0\.\.0"),
    ("contact_geometry-edge-out-of-range", lambda: contact_geometry(box(), ContactSpec("B", 0, 0, 4, 0.3)),
     r"fixed_index = 4 is out of range"),
    ("contact_geometry-not-a-spec", lambda: contact_geometry(box(), ("B", 0, 0, 2, 0.3)), r"spec must be a Contact"),
    ("contact_geometry-not-a-problem", lambda: contact_geometry("box", box().contacts[0]), r"problem must be a Prob"),
    ("contact_geometry-pose-inf", lambda: contact_geometry(box(), box().contacts[0], Pose(0, math.inf, 0)),
     r"pose\.y = inf"),
    ("contact_geometries-pose-str", lambda: contact_geometries(box(), "start"), r"pose must be a Pose"),
    ("ContactGeometry.cone_edge-sense-2", lambda: geoms()[0].cone_edge(2), r"sense = 2; valid: 1, -1"),
    ("ContactGeometry.cone_edge-mu-nan", lambda: geoms()[0].cone_edge(1, mu=NAN), r"mu = nan"),
    ("ContactGeometry.inside_edge-tol-nan", lambda: geoms()[0].inside_edge(NAN), r"tol = nan"),
    ("c_edge_tangent-toward-2", lambda: c_edge_tangent(geoms()[0], geoms()[1], np.array([1.0, 0.0])),
     r"toward must have shape \(3,\)"),
    ("c_edge_tangent-toward-nan", lambda: c_edge_tangent(geoms()[0], geoms()[1], [1.0, NAN, 0.0]), r"finite"),
    ("c_edge_tangent-not-geometry", lambda: c_edge_tangent(geoms()[0], peg().contacts[1], [1.0, 0.0, 0.0]),
     r"gj must be a ContactGeometry"),
    ("c_edge_tangent-rel_tol-negative", lambda: c_edge_tangent(geoms()[0], geoms()[1], [0, 1, 0], rel_tol=-1.0),
     r"rel_tol = -1\.0"),
    ("c_edge_tangent-same-contact", lambda: c_edge_tangent(geoms()[0], geoms()[0], [1.0, 0.0, 0.0]),
     r"degenerate C-edge: the C-face normals .* are parallel"),
    ("c_edge_section-phi-nan", lambda: c_edge_section(peg(), *peg().contacts, NAN), r"phi = nan"),
    ("c_edge_section-tol-negative", lambda: c_edge_section(peg(), *peg().contacts, 0.0, tol=-1.0), r"tol = -1\.0"),
    ("c_edge_section-bad-spec", lambda: c_edge_section(peg(), peg().contacts[0], ContactSpec("A", 7, 0, 3, 0.2), 0.0),
     r"mobile_index = 7 is out of range"),
    ("detect_contacts-tol-negative", lambda: detect_contacts(box().mobile, box().fixed, box().start, -1.0, 0.3),
     r"tol = -1\.0"),
    ("detect_contacts-fixed-polygon", lambda: detect_contacts(box().mobile, box().fixed[0], box().start, 1e-6, 0.3),
     r"fixed must be a tuple of Polygon"),
    ("detect_contacts-pose-none", lambda: detect_contacts(box().mobile, box().fixed, None, 1e-6, 0.3),
     r"pose must be a Pose"),
    ("detect_contacts-mu-nan", lambda: detect_contacts(box().mobile, box().fixed, box().start, 1e-6, NAN), r"mu = nan"),
    # the referee
    ("contact_state-contacts-not-tuple", lambda: contact_state(box(), contacts="B0"), r"contacts must be a tuple"),
    ("contact_state-pose-list", lambda: contact_state(box(), [0.0, 0.25, 0.0]), r"pose must be a Pose"),
    ("predict-v_c-2", lambda: predict(contact_state(box()), [1.0, 0.0]), r"shape \(3,\)"),
    ("predict-v_c-nan", lambda: predict(contact_state(box()), [1.0, NAN, 0.0]), r"finite"),
    ("predict-v_c-text", lambda: predict(contact_state(box()), "fast"), r"three numbers"),
    ("predict-tol-zero", lambda: predict(contact_state(box()), [1.0, 0.0, 0.0], tol=0.0), r"tol must be a number"),
    ("predict-method-bogus", lambda: predict(contact_state(box()), [1.0, 0.0, 0.0], method="bogus"), r"method"),
    ("predict-tol-nan", lambda: predict(contact_state(box()), [1.0, 0.0, 0.0], tol=NAN), r"tol must be a number"),
    # commands
    ("closed_form_command-not-a-problem", lambda: closed_form_command("box"), r"problem must be a Problem"),
    ("closed_form_command-pose-nan", lambda: closed_form_command(box(), pose=Pose(0.0, NAN, 0.0)), r"pose\.y = nan"),
    ("closed_form_command-bad-contact", lambda: closed_form_command(box(), contacts=(ContactSpec("B", 0, 0, 9, 0.3),)),
     r"fixed_index = 9 is out of range"),
    ("closed_form_command-no-contacts", lambda: closed_form_command(box(), contacts=()), r"one or two contacts"),
    ("synthesize-not-a-problem", lambda: synthesize(None), r"problem must be a Problem"),
    ("synthesize-solver-bogus", lambda: synthesize(box(), solver="bogus"), r"bogus"),
    ("synthesize-force_weight-negative", lambda: synthesize(box(), force_weight=-1.0), r"force_weight = -1\.0"),
    ("synthesize-force_margin-nan", lambda: synthesize(box(), force_margin=NAN), r"force_margin = nan"),
    ("synthesize-slide_margin-2", lambda: synthesize(box(), slide_margin=2.0), r"slide_margin = 2\.0"),
    ("synthesize-pose-str", lambda: synthesize(box(), pose="start"), r"pose must be a Pose"),
    ("margins-v_c-2", lambda: margins(box(), [1.0, 0.0]), r"v_c must have shape \(3,\)"),
    ("margins-v_c-inf", lambda: margins(box(), [math.inf, 0.0, 0.0]), r"v_c must be finite"),
    ("margins-not-a-problem", lambda: margins({}, [1.0, 0.0, 0.0]), r"problem must be a Problem"),
    # execution
    ("simulate-method-bogus", lambda: simulate(box(), "bogus"), r"method = 'bogus'; valid: 'closed-form', 'qp'"),
    ("simulate-constant-without-v_c", lambda: simulate(box(), "constant"), r"method='constant' needs v_c"),
    ("simulate-v_c-2", lambda: simulate(box(), "constant", v_c=[1.0, 0.0]), r"v_c must have shape \(3,\)"),
    ("simulate-dt-zero", lambda: simulate(box(), dt=0.0), r"dt = 0\.0 is out of range"),
    ("simulate-dt-nan", lambda: simulate(box(), dt=NAN), r"dt = nan must be finite"),
    ("simulate-dt-inf", lambda: simulate(box(), dt=math.inf), r"dt = inf must be finite"),
    ("simulate-max_steps-negative", lambda: simulate(box(), max_steps=-5), r"max_steps = -5"),
    ("simulate-max_steps-float", lambda: simulate(box(), max_steps=2.5), r"max_steps must be an integer"),
    ("simulate-goal_tol-negative", lambda: simulate(box(), goal_tol=-1.0), r"goal_tol = -1\.0"),
    ("simulate-ambiguity-bogus", lambda: simulate(box(), ambiguity="lucky"), r"ambiguity = 'lucky'"),
    ("simulate-start-nan", lambda: simulate(box(), start=Pose(NAN, 0.0, 0.0)), r"start\.x = nan"),
    ("simulate-plant-not-a-problem", lambda: simulate(box(), plant="box"), r"plant must be a Problem"),
    ("simulate-uncertainty-dict", lambda: simulate(box(), "qp", uncertainty={"mu": [0.2, 0.4]}),
     r"uncertainty must be an Uncertainty"),
    ("simulate-not-a-problem", lambda: simulate("box.toml"), r"problem must be a Problem"),
    ("simulate-resynthesize-zero", lambda: simulate(box(), resynthesize=0), r"resynthesize = 0 is out of range"),
    ("Controller-not-a-problem", lambda: synth.Controller("box.toml"), r"problem must be a Problem"),
    ("Controller-method-bogus", lambda: synth.Controller(box(), "lqr"), r"method = 'lqr'; valid: 'closed-form', 'qp'"),
    ("Controller-robust-closed-form", lambda: synth.Controller(box(), robust=True), r"robust=True needs method='qp'"),
    ("Controller-robust-without-set", lambda: synth.Controller(box(), "qp", robust=True),
     r"robust=True needs an uncertainty set: .*box-on-table.toml has no \[uncertainty\]"),
    ("Controller-robust-string", lambda: synth.Controller(box(), "qp", robust="yes"), r"robust = 'yes'; valid: None"),
    ("Controller-solver-number", lambda: synth.Controller(box(), "qp", solver=3), r"solver = 3; valid"),
    ("Controller-no-contacts", lambda: synth.Controller(box(), contacts=()), r"needs one or two contacts"),
    ("Controller-resynthesize-float", lambda: synth.Controller(box(), resynthesize=2.5),
     r"resynthesize must be an integer"),
    ("Controller.command-pose-nan", lambda: synth.Controller(box()).command(Pose(NAN, 0.0, 0.0)), r"pose\.x = nan"),
    ("Controller.command_many-shape", lambda: synth.Controller(box()).command_many(np.zeros((2, 2))),
     r"poses must be an array of shape \(n, 3\)"),
    ("crosscheck-not-a-problem", lambda: synth.crosscheck("box.toml"), r"problem must be a Problem"),
    ("crosscheck-method-bogus", lambda: synth.crosscheck(box(), "bogus"), r"method = 'bogus'; valid: 'closed-form'"),
    ("crosscheck-mode-bogus", lambda: synth.crosscheck(box(), mode="both"), r"mode = 'both'; valid: 'open', 'closed'"),
    ("crosscheck-engine-bogus", lambda: synth.crosscheck(box(), engine="bullet"),
     r"engine = 'bullet'; valid: 'mujoco', 'drake'"),
    ("crosscheck-uncertainty-dict", lambda: synth.crosscheck(box(), "qp", uncertainty={"mu": [0.2, 0.4]}),
     r"uncertainty must be an Uncertainty"),
    # outside synth.__all__: the sweep and the tasks
    ("sweep-samples-0", lambda: _sweep(samples=0), r"samples = 0 is out of range: valid 1\.\.100000"),
    ("sweep-samples-1e12", lambda: _sweep(samples=10**12), r"samples = 1000000000000 is out of range"),
    ("sweep-samples-float", lambda: _sweep(samples=10.0), r"samples must be an integer"),
    ("sweep-seed-negative", lambda: _sweep(seed=-1), r"seed = -1 is out of range: valid >= 0"),
    ("sweep-workers-0", lambda: _sweep(workers=0), r"workers = 0 is out of range: valid 1\.\.256"),
    ("sweep-methods-unknown", lambda: _sweep(methods=("foo",)), r"methods = \('foo',\); valid: one or both"),
    ("sweep-methods-empty", lambda: _sweep(methods=()), r"methods = \(\); valid"),
    ("sweep-methods-repeated", lambda: _sweep(methods=("qp", "qp")), r"each once"),
    ("sweep-methods-string", lambda: _sweep(methods="qp"), r"methods = 'qp'"),
    ("sweep-dt-nan", lambda: _sweep(dt=NAN), r"dt = nan must be finite"),
    ("sweep-scales-empty", lambda: _sweep(scales=()), r"scales = \(\); valid: one or more"),
    ("sweep-scales-negative", lambda: _sweep(scales=(1.0, -1.0)), r"scales\[1\] = -1\.0"),
    ("sweep-start_error-short", lambda: _sweep(start_error=(0.1, 0.1)), r"start_error = \(0\.1, 0\.1\); valid"),
    ("sweep-source-path", lambda: _sweep(source=str(BOX)), r"source must be a Problem or a Task"),
    ("load_source-deep", lambda: _load_source("a = " + "[" * 5000 + "]" * 5000), r"nested too deeply"),
    ("load_task-not-a-path", lambda: _load_task(3.5), r"the path must be a string"),
    ("run_task-method-bogus", lambda: _run_task(method="bogus"), r"method = 'bogus'; valid: 'closed-form', 'qp'"),
]


def _sweep(source: Any = None, samples: int = 2, **kw: Any) -> Any:
    from synth.analysis.sweep import sweep

    return sweep(box() if source is None else source, samples, **kw)


def _load_source(text: str) -> Any:
    """load_source of ``text`` written to a temporary file."""
    from synth.io.task_file import load_source

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "p.toml"
        path.write_text(text, encoding="utf-8")
        return load_source(path)


def _load_task(path: Any) -> Any:
    from synth.io.task_file import load_task

    return load_task(path)


def _run_task(**kw: Any) -> Any:
    from synth.analysis.task import run_task
    from synth.io.task_file import load_task

    return run_task(load_task(TASK), **kw)


def test_enough_bad_calls_over_the_public_api() -> None:
    """At least 84 bad calls, and every public function and class of synth.__all__ has at least one."""
    assert len(BAD_CALLS) >= 84
    assert len({name for name, _, _ in BAD_CALLS}) == len(BAD_CALLS)
    covered = {name.split("-")[0].split(".")[0] for name, _, _ in BAD_CALLS}
    public = {n for n in synth.__all__ if callable(getattr(synth, n)) and not n.endswith("Error")
              and n not in {"CEdgeSection", "Command", "ContactGeometry", "ContactState", "Margins", "Prediction",
                            "Problem", "SimulationResult", "Solution", "SolverInfo"}}
    assert public <= covered, sorted(public - covered)


@pytest.mark.parametrize(("name", "call", "pattern"), BAD_CALLS, ids=[c[0] for c in BAD_CALLS])
def test_bad_call_raises_a_specific_synth_error(name: str, call: Callable[[], Any], pattern: str) -> None:
    """The bad call raises a SynthError (a ValueError as well for bad input) whose message says what is wrong."""
    with pytest.raises(SynthError) as info:
        call()
    assert re.search(pattern, str(info.value)), str(info.value)
    if isinstance(info.value, (InputError, ProblemFileError)):
        assert isinstance(info.value, ValueError)


def test_input_error_is_exported() -> None:
    """InputError is part of the public API, in the sorted __all__, and is a SynthError and a ValueError."""
    assert "InputError" in synth.__all__ and synth.__all__ == sorted(synth.__all__)
    assert issubclass(synth.InputError, synth.SynthError) and issubclass(synth.InputError, ValueError)


# ---------------------------------------------------------------- the command line


def run_cli(args: list[str]) -> subprocess.CompletedProcess[str]:
    """``python -m synth ARGS`` with a time limit (a hang guard, not a speed assertion)."""
    return subprocess.run([sys.executable, "-m", "synth", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=TIMEOUT)


def _file_cases() -> list[tuple[str, list[str], str, int]]:
    """(id, argv, regex of the error line, exit code) for every bad problem and task file."""
    from .bad_cases import BAD_CASES, BAD_FILES

    cases = []
    for path in sorted((ROOT / "tests" / "bad_problems").glob("*.toml")):
        field = BAD_CASES[path.stem][0]
        where = re.escape(str(path)) + (": " + re.escape(field) if field else "")
        cases.append((f"problem:{path.stem}", ["check", str(path)], rf"^error: {where}[ :]", 1))
    for path in sorted((ROOT / "tests" / "bad_tasks").glob("*.toml")):
        field = BAD_FILES[path.name][0]
        cases.append((f"task:{path.stem}", ["task", str(path), "--method", "closed-form"],
                      rf"^error: {re.escape(str(path))}: {re.escape(field)}[ :]", 1))
    return cases


B = str(BOX)
OUT = str(Path(tempfile.gettempdir()) / "synth-bad-inputs" / "out")  # never created: each case fails before writing
#: (id, argv, regex the error line must match, exit code): 2 for usage errors (argparse), 1 for bad input.
BAD_INVOCATIONS: list[tuple[str, list[str], str, int]] = [
    ("sweep-seed-negative", ["sweep", B, "--seed", "-1"], r"argument --seed: -1 is out of range: valid >= 0", 2),
    ("sweep-seed-text", ["sweep", B, "--seed", "abc"], r"argument --seed: must be an integer", 2),
    ("sweep-methods-unknown", ["sweep", B, "--methods", "foo"], r"argument --methods: must be one or both of", 2),
    ("sweep-methods-empty", ["sweep", B, "--methods", ""], r"argument --methods: .* got ''", 2),
    ("sweep-methods-repeated", ["sweep", B, "--methods", "closed-form,closed-form"], r"argument --methods: .*each once",
     2),
    ("sweep-dt-zero", ["sweep", B, "--dt", "0"], r"argument --dt: must be a finite control period > 0", 2),
    ("sweep-dt-nan", ["sweep", B, "--dt", "nan"], r"argument --dt: must be a finite control period > 0", 2),
    ("sweep-samples-zero", ["sweep", B, "--samples", "0"], r"argument --samples: 0 is out of range: valid 1\.\.100000",
     2),
    ("sweep-samples-1e12", ["sweep", B, "--samples", "1000000000000"], r"argument --samples: 1000000000000 is out",
     2),
    ("sweep-samples-float", ["sweep", B, "--samples", "1e3"], r"argument --samples: must be an integer", 2),
    ("sweep-workers-zero", ["sweep", B, "--workers", "0"], r"argument --workers: 0 is out of range: valid 1\.\.256", 2),
    ("sweep-workers-huge", ["sweep", B, "--workers", "100000"], r"argument --workers: 100000 is out of range", 2),
    ("sweep-scheduler-words", ["sweep", B, "--scheduler", "not an address"], r"argument --scheduler: must be a schedu",
     2),
    ("sweep-scheduler-port", ["sweep", B, "--scheduler", "tcp://127.0.0.1:99999"], r"argument --scheduler: .*65535",
     2),
    ("sweep-scheduler-scheme", ["sweep", B, "--scheduler", "http://host:8786"], r"argument --scheduler", 2),
    ("sweep-scales-zero", ["sweep", B, "--scales", "0,1"], r"argument --scales: must be numbers in \(0, 1000\]", 2),
    ("sweep-scales-huge", ["sweep", B, "--scales", "1e9"], r"argument --scales", 2),
    ("sweep-start-error-negative", ["sweep", B, "--start-error", "-1,0,0"], r"argument --start-error: must be three",
     2),
    ("sweep-missing-file", ["sweep", "no-such-file.toml"], r"^error: no-such-file\.toml: file not found", 1),
    ("simulate-dt-zero", ["simulate", B, "--dt", "0"], r"argument --dt: must be a finite control period > 0", 2),
    ("simulate-dt-negative", ["simulate", B, "--dt", "-1"], r"argument --dt: .* got '-1'", 2),
    ("simulate-dt-nan", ["simulate", B, "--dt", "nan"], r"argument --dt: .* got 'nan'", 2),
    ("simulate-dt-inf", ["simulate", B, "--dt", "inf"], r"argument --dt: .* got 'inf'", 2),
    ("simulate-max-steps-negative", ["simulate", B, "--max-steps", "-5"], r"argument --max-steps: -5 is out of range",
     2),
    ("simulate-max-steps-zero", ["simulate", B, "--max-steps", "0"], r"argument --max-steps: 0 is out of range", 2),
    ("simulate-velocity-short", ["simulate", B, "--velocity", "1,2"], r"argument --velocity: --velocity must be three",
     2),
    ("simulate-velocity-nan", ["simulate", B, "--velocity", "nan,0,0"], r"argument --velocity: .*finite", 2),
    ("simulate-velocity-minus-inf", ["simulate", B, "--velocity", "-inf,0,0"], r"argument --velocity: .*finite", 2),
    ("simulate-method-bogus", ["simulate", B, "--method", "bogus"], r"argument --method: invalid choice: 'bogus'", 2),
    ("simulate-format-xml", ["simulate", B, "--format", "xml"], r"argument --format: invalid choice", 2),
    ("simulate-ambiguity", ["simulate", B, "--ambiguity", "lucky"], r"argument --ambiguity: invalid choice", 2),
    ("simulate-bad-file", ["simulate", str(ROOT / "tests" / "bad_problems" / "goal-x-huge.toml")],
     r"^error: .*goal-x-huge\.toml: goal\.x = 1e\+308 is out of range", 1),
    ("compare-jobs-zero", ["compare", B, "--out", OUT, "--jobs", "0"], r"argument --jobs: 0 is out of range", 2),
    ("compare-no-out", ["compare", B], r"the following arguments are required: --out", 2),
    ("predict-no-velocity", ["predict", B], r"the following arguments are required: --velocity", 2),
    ("predict-velocity-text", ["predict", B, "--velocity", "a,b,c"], r"argument --velocity: --velocity must be three",
     2),
    ("predict-velocity-minus-nan", ["predict", B, "--velocity", "-nan,0,0"], r"argument --velocity: .*finite", 2),
    ("task-dt-zero", ["task", str(TASK), "--dt", "0"], r"argument --dt: must be a finite control period > 0", 2),
    ("task-method-bogus", ["task", str(TASK), "--method", "bogus"], r"argument --method: invalid choice", 2),
    ("task-on-a-problem", ["task", B],
     r"^error: .*box-on-table\.toml: is a problem file \(no \[\[steps\]\]\): run it with synth simulate", 1),
    ("command-method-bogus", ["command", B, "--method", "bogus"], r"argument --method: invalid choice", 2),
    ("command-solver-bogus", ["command", B, "--solver", "nope"], r"^error: .*nope", 1),
    ("check-no-files", ["check"], r"the following arguments are required: FILE", 2),
    ("check-missing-file", ["check", "no-such-file.toml"], r"^error: no-such-file\.toml: file not found", 1),
    ("check-directory", ["check", str(ROOT / "problems")], r"^error: .*problems: is not a regular file", 1),
    ("check-device", ["check", "/dev/null"], r"^error: /dev/null: is not a regular file", 1),
    ("geometry-two-files", ["geometry", B, B], r"unrecognized arguments: .*box-on-table\.toml", 2),
    ("unknown-command", ["frobnicate"], r"argument COMMAND: invalid choice: 'frobnicate'", 2),
    ("unknown-option", ["--nonsense"], r"unrecognized arguments: --nonsense", 2),
]

CLI_CASES = _file_cases() + BAD_INVOCATIONS


@pytest.fixture(scope="module")
def cli_results() -> dict[str, subprocess.CompletedProcess[str] | str]:
    """Every command-line case, run two at a time (the machine has two cores); a case that times out maps to
    the timeout's message."""

    def one(case: tuple[str, list[str], str, int]) -> subprocess.CompletedProcess[str] | str:
        try:
            return run_cli(case[1])
        except subprocess.TimeoutExpired:
            return f"no answer within {TIMEOUT} s"

    with ThreadPoolExecutor(max_workers=2) as ex:
        return dict(zip((c[0] for c in CLI_CASES), ex.map(one, CLI_CASES), strict=True))


def test_enough_bad_files_and_invocations() -> None:
    """At least 100 bad problem and task files, each saying in its first line what is wrong, and 40 bad command
    lines."""
    files = [*sorted((ROOT / "tests" / "bad_problems").glob("*.toml")),
             *sorted((ROOT / "tests" / "bad_tasks").glob("*.toml"))]
    assert len(files) >= 100 and len(BAD_INVOCATIONS) >= 40
    for path in files:
        first = path.read_bytes().removeprefix(b"\xef\xbb\xbf").split(b"\n", 1)[0]
        assert first.startswith(b"# Invalid on purpose"), path.name


@pytest.mark.slow
@pytest.mark.parametrize(("name", "argv", "pattern", "code"), CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_bad_command_line_fails_cleanly(name: str, argv: list[str], pattern: str, code: int,
                                        cli_results: dict[str, subprocess.CompletedProcess[str] | str]) -> None:
    """Exit 1 (bad input) or 2 (usage), one error line naming the file (and field) or the option, no traceback,
    within the time limit."""
    out = cli_results[name]
    assert not isinstance(out, str), out
    assert "Traceback" not in out.stderr + out.stdout
    assert out.returncode == code, out.stderr
    errors = [ln for ln in out.stderr.splitlines() if ln.startswith("error: ") or ": error: " in ln]
    assert len(errors) == 1, out.stderr
    line = errors[0][errors[0].index("error: "):]  # argparse puts "synth COMMAND: " in front
    assert re.search(pattern, line), errors[0]


@pytest.mark.slow
@pytest.mark.parametrize("args", [["predict", B, "--velocity", "-1,0,0", "--json"],
                                  ["predict", B, "--velocity", "-.5,-1e-3,0"],
                                  ["simulate", B, "--velocity", "-1,0,0", "--max-steps", "2"]])
def test_negative_vectors_are_values_not_options(args: list[str]) -> None:
    """`--velocity -1,0,0` is read as the vector (argparse would take it for an option)."""
    out = run_cli(args)
    assert out.returncode in (0, 3), out.stderr
    assert "Traceback" not in out.stderr
