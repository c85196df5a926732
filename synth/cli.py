"""The ``synth`` command line. Heavy modules are imported inside the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

from synth._version import __version__
from synth.cli_args import (
    _count_arg,
    _dt_arg,
    _max_steps_arg,
    _methods_arg,
    _parse_vec,
    _Parser,
    _processes_arg,
    _samples_arg,
    _scales_arg,
    _scheduler_arg,
    _triple_arg,
    _velocity_arg,
    _velocity_text_arg,
)


def _vec(a: Any) -> list[float]:
    return [float(x) for x in a]


def _load(path: str) -> Any:
    from synth.io.problem_file import load_problem

    return load_problem(path)


def cmd_check(args: argparse.Namespace) -> int:
    """Validate problem files and print a summary of each."""
    from synth.report.text import problem_summary

    failed = 0
    for path in args.files:
        try:
            problem = _load(path)
        except Exception as exc:  # noqa: BLE001 - reported, never a traceback
            from synth.errors import SynthError

            if not isinstance(exc, SynthError):
                raise
            print(f"error: {exc}", file=sys.stderr)
            failed += 1
            continue
        print(problem_summary(problem))
        print()
    n = len(args.files)
    print(f"{n - failed} of {n} problem files valid")
    return 1 if failed else 0


def geometry_dict(problem: Any) -> dict[str, Any]:
    """The JSON document of ``synth geometry``."""
    from synth.geometry.cedge import c_edge_tangent
    from synth.geometry.contact import contact_geometries

    gs = contact_geometries(problem)
    out: dict[str, Any] = {"rho": problem.rho, "contacts": []}
    for spec, g in zip(problem.contacts, gs, strict=True):
        out["contacts"].append({
            "type": g.type, "feature": spec.describe(), "mu": g.mu, "gap": g.gap,
            "inside_edge": g.inside_edge(problem.tol), "psi_W": g.psi, "D": g.D,
            "c": _vec(g.c), "n": _vec(g.n), "r": _vec(g.r), "n_prime": _vec(g.n_prime), "n_hat": _vec(g.n_hat),
            "t_r": _vec(g.t_r), "t_p": _vec(g.t_p), "t_s": _vec(g.t_s), "t_q": _vec(g.t_q), "v_f": _vec(g.v_f),
            "e_plus": _vec(g.e_plus), "e_minus": _vec(g.e_minus),
            "ne_plus": g.ne_plus, "ne_minus": g.ne_minus,
        })
    if len(gs) == 2:
        out["c_edge_tangent"] = _vec(c_edge_tangent(gs[0], gs[1], problem.p2 - problem.p1))
    return out


def cmd_geometry(args: argparse.Namespace) -> int:
    """Print the contact frames and friction cones at the start."""
    problem = _load(args.file)
    d = geometry_dict(problem)
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    from synth.report.text import geometry_text

    print(geometry_text(problem, d))
    return 0




def cmd_command(args: argparse.Namespace) -> int:
    """Compute a command and print it with its prediction and margins; exit 0 only when it is guaranteed."""
    from synth.analysis.assessment import assess

    problem = _load(args.file)
    method = "max-margin" if args.objective == "max-margin" else args.method
    if args.paper_literal:
        method = "paper-literal"
    a = assess(problem, method, solver=args.solver, nominal=args.nominal,
               maximize_margin=True if args.maximize_margin else None)
    if a.command is None:
        assert a.error is not None
        raise a.error
    if args.json:
        print(json.dumps(a.to_dict(), indent=2))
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
        print(json.dumps(out, indent=2))
    else:
        from synth.report.text import margins_table

        print(margins_table(problem, out))
    return 0 if every else 3


def cmd_simulate(args: argparse.Namespace) -> int:
    """Closed-loop simulation from the start toward the goal."""
    from pathlib import Path

    from synth.analysis.simulation import simulate

    problem = _load(args.file)
    v_c = _parse_vec(args.velocity, "--velocity") if args.velocity else None
    method = "constant" if v_c is not None else args.method
    stem = f"{problem.name or Path(args.file).stem}-{method}"
    out = _out_dir(args.out, f"simulate {stem}")
    res = simulate(problem, method, v_c=v_c, dt=args.dt, max_steps=args.max_steps, solver=args.solver,
                   progress=True, ambiguity=args.ambiguity,
                   uncertainty=None if args.nominal else problem.uncertainty)
    summary = res.summary()
    if out is not None:
        from synth.report.plot import draw_simulation

        with out.atomic(f"{stem}.{args.format}") as tmp:
            (res.write_csv if args.format == "csv" else res.write_jsonl)(tmp)
        with out.atomic(f"{stem}.png") as tmp:
            draw_simulation(problem, res, tmp)
        summary["trajectory"] = str(out.root / f"{stem}.{args.format}")
        summary["picture"] = str(out.root / f"{stem}.png")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        from synth.report.text import simulation_text

        print(simulation_text(problem, summary))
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
    from synth.report.run import build_report

    out = _out_dir(args.out, "compare")
    try:
        report = build_report(args.files, out, jobs=args.jobs, solver=args.solver, progress=not args.quiet)
    except Interrupted as exc:
        report = exc.result
        print(f"interrupted: wrote the report of the {exc.done} of {exc.total} problems that finished, marked "
              f"partial, to {out.root}", file=sys.stderr)
        return 130
    n, bad = len(report.problems), report.n_failed
    f = report.files
    print(f"wrote {f['html']} and {f['markdown']} ({n} problem{'s' if n != 1 else ''}"
          + (f", {bad} with errors" if bad else "") + f") in {report.seconds:.1f} s")
    return 1 if bad else 0


def cmd_predict(args: argparse.Namespace) -> int:
    """Print every motion the forward model admits for a commanded velocity at the start."""
    import math

    from synth.forward import predict
    from synth.geometry.state import contact_state

    problem = _load(args.file)
    state = contact_state(problem)
    pred = predict(state, args.velocity)
    code = 0 if pred.status == "unique" else 3
    if args.json:
        print(json.dumps(pred.to_dict(), indent=2))
        return code
    # Round-off below 1e-12 of the natural scale prints as 0: |v_c|_inf for speeds,
    # |v_c|_inf max(diag B) for forces. A non-finite number is never printed as a number.
    vscale = max(abs(float(x)) for x in args.velocity) or 1.0
    fscale = vscale * max(float(b) for b in state.damping.diagonal())

    def num(x: float, scale: float = vscale) -> str:
        if not math.isfinite(x):
            return "nan" if math.isnan(x) else "inf" if x > 0 else "-inf"
        return f"{x:.6g}" if abs(x) > 1e-12 * scale else "0"

    def vec(a: Any, scale: float = vscale) -> str:
        return "(" + ", ".join(num(float(x), scale) for x in a) + ")"

    def rng(r: Any, scale: float = vscale) -> str:
        lo, hi = (float(x) for x in r)
        return f"[{num(lo, scale)}, {num(hi, scale)}]"

    n = len(pred.solutions)
    print(f"{problem.name or args.file}: v_c = {vec(args.velocity)}  ->  {pred.status} "
          f"({n} solution{'s' if n != 1 else ''})")
    for j, sol in enumerate(pred.solutions, 1):
        tag = "  [velocity family]" if sol.v_o_range is not None else (
            "  [forces indeterminate]" if sol.indeterminate else "")
        print(f"\nsolution {j}: v_o = {vec(sol.v_o)}{tag}")
        head = ("contact", "mode", "lam_n", "lam_t", "n'.v_o", "v_f.v_o")
        print(f"  {head[0]:<44} {head[1]:<9} " + " ".join(f"{h:>11}" for h in head[2:]))
        for k, spec in enumerate(problem.contacts):
            print(f"  {k}: {spec.describe():<41} {sol.modes[k]:<9} {num(float(sol.lam_n[k]), fscale):>11} "
                  f"{num(float(sol.lam_t[k]), fscale):>11} {num(float(sol.normal_speed[k])):>11} "
                  f"{num(float(sol.sliding_speed[k])):>11}")
            if sol.lam_n_range is not None and sol.lam_t_range is not None:
                print(f"     lam_n in {rng(sol.lam_n_range[k], fscale)}, lam_t in {rng(sol.lam_t_range[k], fscale)}")
        print(f"  reaction (F_x, F_y, tau/rho) = {vec(sol.reaction, fscale)}")
        if sol.v_o_range is not None:
            print("  v_o ranges: " + ", ".join(f"{c} in {rng(r)}" for c, r in zip("xyq", sol.v_o_range, strict=True)))
    return code








def _quiet_dask_logs() -> None:
    """Silence distributed's loggers: they log a lost connection with tracebacks, the command says it in one line."""
    import contextlib
    import logging

    with contextlib.suppress(ImportError):
        import distributed  # noqa: F401 - creates and configures its loggers
    for name in ["distributed", *logging.root.manager.loggerDict]:
        if name == "distributed" or name.startswith("distributed."):
            logging.getLogger(name).setLevel(logging.CRITICAL)






















def cmd_sweep(args: argparse.Namespace) -> int:
    """Monte Carlo sweep of a problem or task file over its uncertainty set."""
    import time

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
    t0 = time.perf_counter()
    stopped: Interrupted | None = None
    try:
        res = sweep(source, args.samples, seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                    scales=args.scales, start_error=args.start_error, methods=tuple(args.methods.split(",")),
                    dt=args.dt, progress=True, records=records, resume=args.resume, plant=plant)
    except Interrupted as exc:
        stopped = exc
        res = exc.result
    res.meta["wall_time_s"] = round(time.perf_counter() - t0, 3)
    if res.resumed:
        print(f"resumed: {res.resumed} of {res.samples} samples were in {records}", file=sys.stderr)
    summary = res.summary()
    if out is not None:
        summary["files"] = write_sweep(res, out)
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
    else:
        print(summary_text(summary))
        if args.plant != "rigid":
            from synth.engines.sweep import side_by_side

            print(side_by_side(summary, args.plant))
        print(f"  wall time {res.meta['wall_time_s']:.1f} s")
        if out is not None:
            print("  wrote " + ", ".join(summary["files"].values()))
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
    from synth.io.task_file import load_task

    task = load_task(args.file)
    stem = f"{task.name or Path(args.file).stem}-{args.method}"
    out = _out_dir(args.out, f"task {stem}")
    res = run_task(task, args.method, robust=not args.nominal, dt=args.dt, solver=args.solver)
    summary = res.summary()
    if out is not None:
        traj = res.trajectory()
        from synth.report.plot import draw_simulation

        with out.atomic(f"{stem}.csv") as tmp:
            traj.write_csv(tmp)
        with out.atomic(f"{stem}.png") as tmp:
            draw_simulation(task.step_problem(len(task.steps) - 1), traj, tmp)
        summary["trajectory"] = str(out.root / f"{stem}.csv")
        summary["picture"] = str(out.root / f"{stem}.png")
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
    else:
        print(f"{task.name} ({args.method}): {'success' if res.success else 'FAILED at ' + res.reason}, "
              f"{res.control_steps} control steps, max penetration {res.max_penetration:.3g}")
        for st in res.steps:
            n = 0 if st.simulation is None else len(st.simulation.steps)
            print(f"  [{st.index}] {st.name:<12} {'ok ' if st.success else 'FAIL'} {st.reason:<14} {n:>4} steps  "
                  f"contacts at start: {', '.join(st.detected) or 'none'}")
            if not st.success:
                print(f"      {st.message}")
    return 0 if res.success else 3


EXIT_STATUS = """exit status:
  0  success: the command's predicted outcome is unique and in the desired modes (command, margins: every
     command; predict: a unique outcome; simulate, task: the goal was reached; check, compare: every file ok)
  1  bad input or a failed solve (the message names the file, field or option)
  2  usage error
  3  a result was computed but is not guaranteed (ambiguous outcome, other modes, no solution, goal not
     reached); the output still shows it"""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``synth``."""
    p = _Parser(prog="synth", description="Velocity commands for compliant planar "
                "motions with friction (Rosell, Basañez, Suárez), checked by an exact forward model.",
                epilog=EXIT_STATUS, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"synth {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("check", help="validate problem files and summarize them",
                       description="Validate problem files; print polygons, rho and each contact's gap at the start.")
    s.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML)")
    s.set_defaults(func=cmd_check)

    s = sub.add_parser("geometry", help="contact frames and friction cones at the start",
                       description="Print n', the contact frames, v_f and the friction-cone edges of each "
                       "contact at the start.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_geometry)

    s = sub.add_parser("predict", help="every motion the forward model admits for a commanded velocity",
                       description="Run the exact forward model at the start: every quasi-static motion (velocity, "
                       "contact modes and forces) for the commanded velocity.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--velocity", required=True, type=_velocity_arg, metavar="VX,VY,VQ",
                   help="commanded velocity (v_x, v_y, v_q = rho omega) [length/s]")
    s.add_argument("--json", action="store_true", help="print JSON (Prediction.to_dict())")
    s.set_defaults(func=cmd_predict)

    s = sub.add_parser("command", help="the command for a problem, with its prediction and margins",
                       description="Compute the commanded velocity (QP by default, or the paper's closed form).")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--method", choices=["qp", "closed-form"], default="qp")
    s.add_argument("--objective", choices=["tracking", "max-margin"], default="tracking",
                   help="qp: follow the desired motion (tracking) or maximize the certified uncertainty scale "
                   "within the push budget (max-margin, seconds)")
    s.add_argument("--nominal", action="store_true", help="ignore [uncertainty]")
    s.add_argument("--solver", default=None, help="qpsolvers backend (default daqp)")
    s.add_argument("--maximize-margin", action="store_true", help="two contacts: maximize the smaller normal force")
    s.add_argument("--paper-literal", action="store_true", help="closed form exactly as printed (with its errors)")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_command)

    s = sub.add_parser("margins", help="closed-form, QP and max-margin margins side by side",
                       description="Robustness margins of the closed-form, tracking-QP and max-margin commands: "
                       "each is a guarantee (the outcome is unique and in the desired modes throughout; "
                       "docs/margins.md). Exit code 0 when every command is guaranteed, 3 otherwise.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--solver", default=None)
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_margins)

    s = sub.add_parser("simulate", help="closed-loop simulation toward the goal",
                       description="Execute the compliant motion from the start toward the goal with the forward "
                       "model as the plant. Exit code 0 when the goal is reached, 3 otherwise.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--method", choices=["closed-form", "qp"], default="qp")
    s.add_argument("--velocity", default=None, type=_velocity_text_arg, metavar="VX,VY,VQ",
                   help="a constant command instead")
    s.add_argument("--dt", type=_dt_arg, default=None, help="control period [s] (default 0.01 size/speed)")
    s.add_argument("--max-steps", type=_max_steps_arg, default=None)
    s.add_argument("--solver", default=None)
    s.add_argument("--nominal", action="store_true", help="qp: ignore [uncertainty]")
    s.add_argument("--ambiguity", choices=["pessimistic", "desired"], default="pessimistic",
                   help="which forward solution to follow when there are several")
    s.add_argument("--out", default=None, metavar="DIR", help="write the trajectory and a picture here")
    s.add_argument("--format", choices=["csv", "jsonl"], default="csv")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("compare", help="HTML and Markdown report: closed form vs QP vs the printed paper",
                       description="For every problem: the closed-form, QP and paper-literal commands, their "
                       "forward-model outcomes, margins and closed-loop runs, in a self-contained HTML page "
                       "(DIR/index.html) and a Markdown twin (DIR/report.md, pictures in DIR/img/). Problems "
                       "with errors are reported, not fatal; exit code 1 if a file did not load.")
    s.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML)")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    s.add_argument("--jobs", type=_processes_arg, default=None, metavar="N",
                   help="worker processes (default: the CPUs)")
    s.add_argument("--solver", default=None, help="qpsolvers backend of the QP (default daqp)")
    s.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    s.set_defaults(func=cmd_compare)

    s = sub.add_parser("sweep", help="Monte Carlo success rates under the uncertainty set",
                       description="Draw perturbed worlds (friction, contact normals and positions, start pose) from "
                       "the file's [uncertainty] at several scales, run the closed-loop simulation with the closed "
                       "form and the robust QP in each, and report success rates with Wilson 95% intervals, margin "
                       "distributions, a CSV and plots (docs/sweep.md). FILE is a problem or a task file.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--samples", type=_samples_arg, default=100,
                   help="number of sampled worlds, 1 to 100000 (default 100)")
    s.add_argument("--seed", type=_count_arg(0, None, "a root seed"), default=0,
                   help="root seed >= 0; the same seed gives the same CSV (default 0)")
    s.add_argument("--workers", type=_processes_arg, default=None, help="local worker processes (default: all cores)")
    s.add_argument("--scheduler", type=_scheduler_arg, default=None, metavar="ADDRESS",
                   help="run on a Dask distributed scheduler (tcp://host:port)")
    s.add_argument("--scales", type=_scales_arg, default=(0.25, 0.5, 1.0, 1.5, 2.0), metavar="S1,S2,...",
                   help="scales of the uncertainty set, cycled over the samples (default 0.25,0.5,1,1.5,2)")
    s.add_argument("--start-error", type=_triple_arg, default=None, metavar="DX,DY,DPHI",
                   help="start-pose error bounds at scale 1 (default: position,position,normal_angle)")
    s.add_argument("--methods", type=_methods_arg, default="closed-form,qp",
                   help="comma-separated: closed-form, qp (each once)")
    s.add_argument("--dt", type=_dt_arg, default=None, help="control period [s] (default: the simulator's)")
    s.add_argument("--plant", choices=["rigid", "mujoco", "drake"], default="rigid",
                   help="also run every sample in this engine, beside synth's rigid model (docs/engines.md)")
    s.add_argument("--out", default=None, metavar="DIR", help="write samples.jsonl (records, as samples finish), "
                   "samples.csv, summary.json and plots here")
    s.add_argument("--resume", action="store_true", help="continue the interrupted sweep in --out DIR (same FILE "
                   "and options)")
    s.add_argument("--json", action="store_true", help="print the JSON summary")
    s.set_defaults(func=cmd_sweep)

    s = sub.add_parser("task", help="execute a task file (a sequence of contact situations)",
                       description="Run the steps of a task file end to end in the simulator (docs/task-format.md). "
                       "Exit code 0 when every step succeeds, 3 otherwise.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--method", choices=["closed-form", "qp"], default="qp")
    s.add_argument("--nominal", action="store_true", help="QP: ignore [uncertainty] (nominal commands)")
    s.add_argument("--dt", type=_dt_arg, default=None, help="control period [s]")
    s.add_argument("--solver", default=None)
    s.add_argument("--out", default=None, metavar="DIR", help="write the trajectory CSV and a picture here")
    s.add_argument("--json", action="store_true")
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
