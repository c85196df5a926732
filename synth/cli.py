"""The ``synth`` command line. Heavy modules are imported inside the subcommands.

Every subcommand prints text, or with ``--json`` one JSON document of the schema ``synth/schemas/<command>.schema.json``
(``docs/output-format.md``); a command that writes files ends by naming every path it wrote.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

from synth._version import __version__
from synth.cli_args import (
    EXIT_STATUS,
    _count_arg,
    _dt_arg,
    _Formatter,
    _max_steps_arg,
    _methods_arg,
    _parse_vec,
    _Parser,
    _processes_arg,
    _quiet_dask_logs,
    _samples_arg,
    _scales_arg,
    _scheduler_arg,
    _triple_arg,
    _velocity_arg,
    _velocity_text_arg,
    elapsed,
)


def _vec(a: Any) -> list[float]:
    return [float(x) for x in a]


def _load(path: str) -> Any:
    from synth.io.problem_file import load_problem

    return load_problem(path)


def _print_json(schema: str, body: dict[str, Any], units: Any = None) -> None:
    from synth.io.serialize import document, dumps

    print(dumps(document(schema, body, units=units)))


def _done(files: dict[str, str]) -> None:
    """The last line of a command that wrote files (text output; with ``--json`` the paths are the ``files`` key)."""
    from synth.report.text import files_line

    if files:
        print(files_line(files))


def cmd_check(args: argparse.Namespace) -> int:
    """Validate problem and task files and print a summary of each (the goal checked against the contacts)."""
    from synth.errors import SynthError
    from synth.io.problem_file import make_problem, read_toml
    from synth.io.task_file import is_task_data, make_task
    from synth.report.text import problem_summary

    entries: list[dict[str, Any]] = []
    for path in args.files:
        entry: dict[str, Any] = {"path": path}
        try:
            data = read_toml(path)
            if is_task_data(data):
                task = make_task(data, path=path)
                names = ", ".join(f"{s.name} (until {s.until})" for s in task.steps)
                entry.update(kind="task", valid=True, name=task.name, steps=[s.name for s in task.steps])
                text = (f"{path}: a task file ({len(task.steps)} steps: {names}), valid; this is a task file: run it "
                        f"with synth task {path} (or synth sweep {path})")
            else:
                problem = make_problem(data, path=path)
                entry.update(kind="problem", valid=True, problem=problem.to_dict(), goal=problem.goal_check())
                text = problem_summary(problem)
                if args.project_goal and not problem.goal_check().on_contacts:
                    g = problem.with_goal_on_contacts().goal
                    entry["projected_goal"] = g
                    text += ("\n  the goal moved onto the contacts (--project-goal; paste it into the file):\n"
                             f"    [goal]\n    x = {g.x!r}\n    y = {g.y!r}\n    phi = {g.phi!r}")
        except SynthError as exc:
            entry.update(valid=False, error=str(exc))
            print(f"error: {exc}", file=sys.stderr)
            entries.append(entry)
            continue
        entries.append(entry)
        if not args.json:
            print(text)
            print()
    n, bad = len(entries), sum(1 for e in entries if not e["valid"])
    if args.json:
        _print_json("check", {"files": entries, "valid": n - bad, "total": n})
    else:
        print(f"{n - bad} of {n} files valid")
    return 1 if bad else 0


def cmd_geometry(args: argparse.Namespace) -> int:
    """Print the contact frames and friction cones at the start."""
    problem = _load(args.file)
    from synth.cli_documents import geometry_dict

    d = geometry_dict(problem)
    if args.json:
        _print_json("geometry", d, problem.units)
        return 0
    from synth.report.text import geometry_text

    print(geometry_text(problem, d))
    return 0


def _method(args: argparse.Namespace) -> str:
    if args.paper_literal:
        return "paper-literal"
    return "max-margin" if args.objective == "max-margin" else str(args.method)


def cmd_command(args: argparse.Namespace) -> int:
    """Compute a command and print it with its prediction and margins; exit 0 only when it is guaranteed."""
    from synth.analysis.assessment import assess

    problem = _load(args.file)
    a = assess(problem, _method(args), solver=args.solver, nominal=args.nominal,
               maximize_margin=True if args.maximize_margin else None)
    if a.command is None:
        assert a.error is not None
        raise a.error
    if args.json:
        _print_json("command", {"problem": problem.path, "contacts": [c.label() for c in problem.contacts],
                                "nominal": bool(args.nominal), **a.to_dict()}, problem.units)
    else:
        from synth.report.text import command_text

        print(command_text(problem, a))
    return 0 if a.guaranteed else 3


def cmd_margins(args: argparse.Namespace) -> int:
    """The closed-form, tracking-QP and max-margin commands side by side with their margins."""
    from synth.analysis.assessment import assess

    problem = _load(args.file)
    out: dict[str, Any] = {}
    every = True
    for name in ("closed-form", "qp", "max-margin"):
        a = assess(problem, name, solver=args.solver)
        out[name] = a.to_dict()
        every = every and a.guaranteed
    if args.json:
        _print_json("margins", {"problem": problem.path, "contacts": [c.label() for c in problem.contacts],
                                "methods": out, "guaranteed": every}, problem.units)
    else:
        from synth.report.text import margins_table

        print(margins_table(problem, out))
    return 0 if every else 3


def _moved_goal(problem: Any) -> tuple[Any, str]:
    """``--project-goal``: the problem with its goal on the contacts, and a line saying how far it moved."""
    gc = problem.goal_check()
    if gc.on_contacts:
        return problem, "the goal is on the contacts already (--project-goal)"
    moved = problem.with_goal_on_contacts()
    g = moved.goal
    return moved, (f"the goal moved onto the contacts by {gc.distance:.3g} {problem.units.of('length')}: "
                   f"({g.x:.6g}, {g.y:.6g}, {g.phi:.6g}) (--project-goal)")


def cmd_simulate(args: argparse.Namespace) -> int:
    """Closed-loop simulation from the start toward the goal."""
    from pathlib import Path

    from synth.analysis.simulation import simulate
    from synth.errors import InputError

    problem = _load(args.file)
    note = ""
    if args.project_goal:
        problem, note = _moved_goal(problem)
    if args.animate and not args.out:
        raise InputError("--animate needs --out DIR, the directory the animation is written to")
    if args.animate:
        from synth.report.animate import check_writer

        check_writer(args.animate)
    v_c = _parse_vec(args.velocity, "--velocity") if args.velocity else None
    method = "constant" if v_c is not None else args.method
    stem = f"{problem.name or Path(args.file).stem}-{method}"
    out = _out_dir(args.out, f"simulate {stem}")
    res = simulate(problem, method, v_c=v_c, dt=args.dt, max_steps=args.max_steps, solver=args.solver,
                   progress=True, ambiguity=args.ambiguity, nominal=args.nominal)
    files: dict[str, str] = {}
    if out is not None:
        from synth.report.plot import draw_simulation
        from synth.report.timeplot import draw_time_plots

        with out.atomic(f"{stem}.{args.format}") as tmp:
            (res.write_csv if args.format == "csv" else res.write_jsonl)(tmp)
        files["trajectory"] = str(out.root / f"{stem}.{args.format}")
        with out.atomic(f"{stem}.png") as tmp:
            draw_simulation(problem, res, tmp)
        files["picture"] = str(out.root / f"{stem}.png")
        with out.atomic(f"{stem}-time.png") as tmp:
            draw_time_plots(problem, res, tmp)
        files["time_plots"] = str(out.root / f"{stem}-time.png")
        if args.animate and res.steps:
            from synth.report.animate import animate_simulation

            with out.atomic(f"{stem}.{args.animate}") as tmp:
                animate_simulation(problem, res, tmp, fmt=args.animate)
            files["animation"] = str(out.root / f"{stem}.{args.animate}")
    robust = method == "qp" and not args.nominal and problem.uncertainty is not None
    if args.json:
        _print_json("simulate", {"problem": problem.path, "goal": problem.goal, "robust": robust, **res.to_dict(),
                                 "files": files}, problem.units)
    else:
        if note:
            print(note)
        print(res.summary())
        _done(files)
    return 0 if res.reached_goal else 3


def _out_dir(path: str | None, group: str, keep: Sequence[str] = ()) -> Any:
    """The ``--out`` directory of a run (:class:`synth.io.outputs.OutputDir`), checked before any
    computation; None without ``--out``."""
    if not path:
        return None
    from synth.io.outputs import OutputDir

    return OutputDir(path, group, keep=keep)


def cmd_compare(args: argparse.Namespace) -> int:
    """The comparison report: closed form, QP and paper-literal commands over problem files."""
    from synth.analysis.pool import Interrupted
    from synth.report.engine import resolve_engine
    from synth.report.run import build_report, report_document

    engine = resolve_engine(args.engine)  # an engine asked for and not installed: said before any work
    out = _out_dir(args.out, "compare")
    try:
        report = build_report(args.files, out, jobs=args.jobs, solver=args.solver, progress=not args.quiet,
                              engine=engine)
    except Interrupted as exc:
        report = exc.result
        print(f"interrupted: wrote the report of the {exc.done} of {exc.total} problems that finished, marked "
              f"partial, to {out.root}", file=sys.stderr)
        return 130
    n, bad = len(report.problems), report.n_failed
    files = {k: str(v) for k, v in report.files.items()}
    if args.json:
        from synth.io.serialize import dumps

        print(dumps({**report_document(report), "files": files}))
    else:
        pictures = sum(len(p.images) for p in report.problems)
        print(f"{n} problem{'s' if n != 1 else ''}" + (f", {bad} with errors" if bad else "")
              + f", in {report.seconds:.1f} s; {pictures} pictures in {out.root / 'img'}")
        _done(files)
    return 1 if bad else 0


def cmd_predict(args: argparse.Namespace) -> int:
    """Print every motion the forward model admits for a commanded velocity at the start."""
    from synth.commands.result import prediction_dict
    from synth.forward import predict
    from synth.geometry.state import contact_state
    from synth.model.units import twist_dict

    problem = _load(args.file)
    state = contact_state(problem)
    pred = predict(state, args.velocity)
    code = 0 if pred.status == "unique" else 3
    if args.json:
        phi = problem.start.phi
        _print_json("predict", {"problem": problem.path, "contacts": [c.label() for c in problem.contacts],
                                "v_c": _vec(args.velocity), "twist_world": twist_dict(args.velocity, problem.rho, phi,
                                                                                      "world"),
                                "twist_object": twist_dict(args.velocity, problem.rho, phi, "object"),
                                **prediction_dict(pred, problem.rho, phi)}, problem.units)
        return code
    from synth.report.text import predict_text

    print(predict_text(problem, args.velocity, pred, state.damping))
    return code


def cmd_sweep(args: argparse.Namespace) -> int:
    """Monte Carlo sweep of a problem or task file over its uncertainty set."""
    from synth.analysis.pool import Interrupted
    from synth.analysis.records import RECORDS
    from synth.analysis.sweep import sweep
    from synth.errors import SynthError
    from synth.io.task_file import load_source
    from synth.report.sweep import summary_text, write_sweep

    source = load_source(args.file)
    if args.samples < 1:
        raise SynthError(f"--samples must be >= 1, got {args.samples}")
    if args.resume and not args.out:
        raise SynthError("--resume needs --out DIR, the directory of the sweep to continue")
    out = _out_dir(args.out, "sweep", keep=(RECORDS,) if args.resume else ())
    if args.scheduler:
        _quiet_dask_logs()
    records = None if out is None else out.path(RECORDS)
    plant = None
    if args.plant != "rigid":
        from synth.engines.sweep import engine_plant

        plant = engine_plant(args.plant)
    stopped: Interrupted | None = None
    try:
        res = sweep(source, args.samples, seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                    scales=args.scales, start_error=args.start_error, methods=tuple(args.methods.split(",")),
                    dt=args.dt, progress=True, records=records, resume=args.resume, plant=plant)
    except Interrupted as exc:
        stopped = exc
        res = exc.result
    res.meta["wall_time_s"] = round(elapsed(), 3)  # the whole run, start-up included
    if res.resumed:
        print(f"resumed: {res.resumed} of {res.samples} samples were in {records}", file=sys.stderr)
    summary = res.summary()
    files: dict[str, str] = {} if out is None else write_sweep(res, out)
    if args.json:
        from synth.model.task import Task

        base = source.base if isinstance(source, Task) else source
        _print_json("sweep", {**summary, "files": files}, base.units)
    else:
        print(summary_text(summary))
        if args.plant != "rigid":
            from synth.engines.sweep import side_by_side

            print(side_by_side(summary, args.plant))
        total = f", {elapsed():.1f} s with the files written" if files else ""
        print(f"  wall time {res.meta['wall_time_s']:.1f} s to the last sample (start-up included){total}")
        _done(files)
    if stopped is not None:
        kept = f"kept {res.samples_done} of {res.samples} samples"
        print(f"interrupted: {kept} in {records}; continue with the same command and --resume" if records else
              f"interrupted: {res.samples_done} of {res.samples} samples finished (not saved: no --out)",
              file=sys.stderr)
        return 130
    return 0


def cmd_task(args: argparse.Namespace) -> int:
    """Execute a task file's steps end to end."""
    from pathlib import Path

    from synth.analysis.task import run_task
    from synth.errors import ProblemFileError
    from synth.io.problem_file import read_toml
    from synth.io.task_file import is_task_data, make_task

    data = read_toml(args.file)
    if not is_task_data(data) and isinstance(data, dict) and "goal" in data:
        raise ProblemFileError(args.file, "", "is a problem file (no [[steps]]): run it with synth simulate "
                               f"{args.file}; a task file lists its [[steps]] (docs/task-format.md)")
    task = make_task(data, path=args.file)
    stem = f"{task.name or Path(args.file).stem}-{args.method}"
    out = _out_dir(args.out, f"task {stem}")
    res = run_task(task, args.method, robust=not args.nominal, dt=args.dt, solver=args.solver)
    files: dict[str, str] = {}
    if out is not None:
        from synth.report.plot import draw_simulation
        from synth.report.timeplot import draw_time_plots

        traj = res.trajectory()
        last = task.step_problem(len(task.steps) - 1)
        stops = "; ".join(f"[{s.index}] {s.name}: {s.stop}" for s in res.steps)
        with out.atomic(f"{stem}.csv") as tmp:
            traj.write_csv(tmp)
        files["trajectory"] = str(out.root / f"{stem}.csv")
        title = f"{task.name} ({args.method}): " + ("each step ended by its stop condition (see below)"
                                                    if res.success else f"failed: {res.reason}")
        with out.atomic(f"{stem}.png") as tmp:
            draw_simulation(last, traj, tmp, caption=f"Steps: {stops}.", title=title)
        files["picture"] = str(out.root / f"{stem}.png")
        with out.atomic(f"{stem}-time.png") as tmp:
            draw_time_plots(last, traj, tmp, caption=f"Steps: {stops}.")
        files["time_plots"] = str(out.root / f"{stem}-time.png")
    if args.json:
        _print_json("task", {**res.to_dict(), "robust": args.method == "qp" and not args.nominal
                             and task.uncertainty is not None, "files": files}, task.base.units)
    else:
        print(res.summary())
        _done(files)
    return 0 if res.success else 3


def _sub(sub: Any, name: str, help: str, description: str) -> Any:
    return sub.add_parser(name, help=help, description=description, epilog=EXIT_STATUS, formatter_class=_Formatter)


def _json_flag(s: Any, what: str) -> None:
    s.add_argument("--json", action="store_true", help=f"print one JSON document ({what}; docs/output-format.md)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``synth``."""
    p = _Parser(prog="synth", description="Velocity commands for compliant planar "
                "motions with friction (Rosell, Basañez, Suárez), checked by an exact forward model.",
                epilog=EXIT_STATUS, formatter_class=_Formatter)
    p.add_argument("--version", action="version", version=f"synth {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    solver_help = "qpsolvers backend of the QP (default daqp)"

    s = _sub(sub, "check", "validate problem and task files and summarize them",
             "Validate problem files (and task files, which are run by synth task); print polygons, rho, each "
             "contact's gap at the start, and whether the goal lies on the contacts' C-face / C-edge.")
    s.add_argument("files", nargs="+", metavar="FILE", help="problem or task files (TOML)")
    s.add_argument("--project-goal", action="store_true", help="also print the goal moved onto the contacts (its "
                   "orientation kept), to paste into the file")
    _json_flag(s, "schema check")
    s.set_defaults(func=cmd_check)

    s = _sub(sub, "geometry", "contact frames and friction cones at the start",
             "Print n', the contact frames, v_f and the friction-cone edges of each contact at the start.")
    s.add_argument("file", metavar="FILE", help="problem file (TOML)")
    _json_flag(s, "schema geometry")
    s.set_defaults(func=cmd_geometry)

    s = _sub(sub, "predict", "every motion the forward model admits for a commanded velocity",
             "Run the exact forward model at the start: every quasi-static motion (velocity, contact modes and "
             "forces) for the commanded velocity.")
    s.add_argument("file", metavar="FILE", help="problem file (TOML)")
    s.add_argument("--velocity", required=True, type=_velocity_arg, metavar="VX,VY,VQ",
                   help="commanded velocity (v_x, v_y, v_q = rho omega) [length/s]; a negative first component "
                   "is fine (--velocity -1,0,0)")
    _json_flag(s, "schema predict")
    s.set_defaults(func=cmd_predict)

    s = _sub(sub, "command", "the command for a problem, with its prediction and margins",
             "Compute the commanded velocity at the start: the QP (robust over [uncertainty]), the paper's closed "
             "form, the max-margin command or the closed form as printed; its predicted outcome, its twist and its "
             "margins.")
    s.add_argument("file", metavar="FILE", help="problem file (TOML)")
    s.add_argument("--method", choices=["qp", "closed-form", "max-margin", "paper-literal"], default="qp",
                   help="qp: the tracking QP; closed-form: Props. 5-8, errata corrected; max-margin: the largest "
                   "certified uncertainty scale within the push budget (seconds); paper-literal: the closed form as "
                   "printed")
    s.add_argument("--objective", choices=["tracking", "max-margin"], default="tracking",
                   help="qp: follow the desired motion (tracking) or --objective max-margin, the same as "
                   "--method max-margin")
    s.add_argument("--nominal", action="store_true", help="ignore [uncertainty] (the nominal QP)")
    s.add_argument("--solver", default=None, help=solver_help)
    s.add_argument("--maximize-margin", action="store_true", help="two contacts: maximize the smaller normal force")
    s.add_argument("--paper-literal", action="store_true", help="the same as --method paper-literal")
    _json_flag(s, "schema command")
    s.set_defaults(func=cmd_command)

    s = _sub(sub, "margins", "closed-form, QP and max-margin margins side by side",
             "Robustness margins of the closed-form, tracking-QP and max-margin commands: each is a guarantee (the "
             "outcome is unique and in the desired modes throughout; docs/margins.md).")
    s.add_argument("file", metavar="FILE", help="problem file (TOML)")
    s.add_argument("--solver", default=None, help=solver_help)
    _json_flag(s, "schema margins")
    s.set_defaults(func=cmd_margins)

    s = _sub(sub, "simulate", "closed-loop simulation toward the goal",
             "Execute the compliant motion from the start toward the goal with the forward model as the plant. The "
             "default command is the QP, robust over the file's [uncertainty] when it has one.")
    s.add_argument("file", metavar="FILE", help="problem file (TOML)")
    s.add_argument("--method", choices=["qp", "closed-form"], default="qp",
                   help="the command recomputed at every control step")
    s.add_argument("--velocity", default=None, type=_velocity_text_arg, metavar="VX,VY,VQ",
                   help="a constant command (v_x, v_y, v_q) [length/s] instead")
    s.add_argument("--dt", type=_dt_arg, default=None, help="control period [s] (default 0.01 size/speed)")
    s.add_argument("--max-steps", type=_max_steps_arg, default=None,
                   help="most control steps (default 20 times the steps at full speed, plus 200)")
    s.add_argument("--solver", default=None, help=solver_help)
    s.add_argument("--nominal", action="store_true", help="qp: ignore [uncertainty] (the nominal QP)")
    s.add_argument("--ambiguity", choices=["pessimistic", "desired"], default="pessimistic",
                   help="which forward solution to follow when there are several")
    s.add_argument("--project-goal", action="store_true", help="move the goal onto the contacts' C-face / C-edge "
                   "first (its orientation kept; see synth check)")
    s.add_argument("--out", default=None, metavar="DIR", help="write the trajectory, its picture and time plots here")
    s.add_argument("--format", choices=["csv", "jsonl"], default="csv", help="trajectory file format")
    s.add_argument("--animate", nargs="?", const="gif", default=None, choices=["gif", "mp4"], metavar="FORMAT",
                   help="also write an animation of the run into --out: gif (Pillow, the default) or mp4 (ffmpeg)")
    _json_flag(s, "schema simulate")
    s.set_defaults(func=cmd_simulate)

    s = _sub(sub, "compare", "HTML and Markdown report: closed-form vs qp vs paper-literal",
             "For every problem: the closed-form, QP and paper-literal commands, their forward-model outcomes, "
             "margins and closed-loop runs, in a self-contained HTML page (DIR/index.html), a Markdown twin "
             "(DIR/report.md, pictures in DIR/img/) and the numbers (DIR/report.json). Problems with errors are "
             "reported, not fatal.")
    s.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML)")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    s.add_argument("--jobs", type=_processes_arg, default=None, metavar="N",
                   help="worker processes (default: the CPUs)")
    s.add_argument("--solver", default=None, help=solver_help)
    s.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    s.add_argument("--engine", choices=("auto", "none", "mujoco", "drake"), default="auto",
                   help="also run both commands on a physics engine (open and closed loop) and add a column "
                        "'<engine> agrees' and the paths picture (docs/engines.md); auto: MuJoCo when installed "
                        "(default: auto)")
    _json_flag(s, "schema report, the content of DIR/report.json")
    s.set_defaults(func=cmd_compare)

    s = _sub(sub, "sweep", "Monte Carlo success rates under the uncertainty set",
             "Draw perturbed worlds (friction, contact normals and positions, start pose) from the file's "
             "[uncertainty] at several scales, run the closed-loop simulation with each method in each, and report "
             "success rates with Wilson 95% intervals, margin distributions, a CSV and plots (docs/sweep.md). FILE "
             "is a problem or a task file.")
    s.add_argument("file", metavar="FILE", help="problem or task file (TOML)")
    s.add_argument("--samples", type=_samples_arg, default=100, help="number of sampled worlds, 1 to 100000")
    s.add_argument("--seed", type=_count_arg(0, None, "a root seed"), default=0,
                   help="root seed >= 0; the same seed gives the same CSV")
    s.add_argument("--workers", type=_processes_arg, default=None, help="local worker processes (default: all cores)")
    s.add_argument("--scheduler", type=_scheduler_arg, default=None, metavar="ADDRESS",
                   help="run on a Dask distributed scheduler (tcp://host:port)")
    s.add_argument("--scales", type=_scales_arg, default=(0.25, 0.5, 1.0, 1.5, 2.0), metavar="S1,S2,...",
                   help="scales of the uncertainty set, cycled over the samples")
    s.add_argument("--start-error", type=_triple_arg, default=None, metavar="DX,DY,DPHI",
                   help="start-pose error bounds at scale 1 (default: position,position,normal_angle)")
    s.add_argument("--methods", type=_methods_arg, default="closed-form,qp",
                   help="comma-separated: qp (the default method, robust over [uncertainty]) and closed-form, the "
                   "baseline it is compared with")
    s.add_argument("--dt", type=_dt_arg, default=None, help="control period [s] (default: the simulator's)")
    s.add_argument("--plant", choices=["rigid", "mujoco", "drake"], default="rigid",
                   help="also run every sample in this engine, beside synth's rigid model (docs/engines.md)")
    s.add_argument("--out", default=None, metavar="DIR", help="write samples.jsonl (records, as samples finish), "
                   "samples.csv, summary.json and plots here")
    s.add_argument("--resume", action="store_true", help="continue the interrupted sweep in --out DIR (same FILE "
                   "and options)")
    _json_flag(s, "schema sweep")
    s.set_defaults(func=cmd_sweep)

    s = _sub(sub, "task", "execute a task file (a sequence of contact situations)",
             "Run the steps of a task file end to end in the simulator (docs/task-format.md). The default command "
             "is the QP, robust over the file's [uncertainty] when it has one.")
    s.add_argument("file", metavar="FILE", help="task file (TOML with [[steps]])")
    s.add_argument("--method", choices=["qp", "closed-form"], default="qp",
                   help="the command of the contact steps (free steps move at constant velocity)")
    s.add_argument("--nominal", action="store_true", help="qp: ignore [uncertainty] (nominal commands)")
    s.add_argument("--dt", type=_dt_arg, default=None, help="control period [s] (default 0.01 size/speed)")
    s.add_argument("--solver", default=None, help=solver_help)
    s.add_argument("--out", default=None, metavar="DIR", help="write the trajectory CSV, its picture and time "
                   "plots here")
    _json_flag(s, "schema task")
    s.set_defaults(func=cmd_task)

    from synth.engines.cli import add_crosscheck_parser

    add_crosscheck_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``synth`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    func: Callable[[argparse.Namespace], int] = args.func
    from synth.analysis.threads import pin_threads
    from synth.errors import SynthError

    pin_threads()  # one BLAS / OpenMP thread here and in the workers (synth.analysis.threads)

    try:
        return func(args)
    except SynthError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
