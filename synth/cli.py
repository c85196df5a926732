"""The ``synth`` command line. Heavy modules are imported inside the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

from . import __version__


def _vec(a: Any) -> list[float]:
    return [float(x) for x in a]


def _load(path: str) -> Any:
    from .problem_file import load_problem

    return load_problem(path)


def cmd_check(args: argparse.Namespace) -> int:
    """Validate problem files and print a summary of each."""
    from .report_text import problem_summary

    failed = 0
    for path in args.files:
        try:
            problem = _load(path)
        except Exception as exc:  # noqa: BLE001 - reported, never a traceback
            from .errors import SynthError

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
    from .cedge import c_edge_tangent
    from .contact import contact_geometries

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
    from .report_text import geometry_text

    print(geometry_text(problem, d))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``synth``."""
    p = argparse.ArgumentParser(prog="synth", description="Velocity commands for compliant planar "
                                "motions with friction (Rosell, Basañez, Suárez), checked by an exact forward model.")
    p.add_argument("--version", action="version", version=f"synth {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("check", help="validate problem files and summarize them",
                       description="Validate problem files; print polygons, rho and each contact's gap at the start.")
    s.add_argument("files", nargs="+", metavar="FILE", help="problem files (TOML)")
    s.set_defaults(func=cmd_check)

    s = sub.add_parser("geometry", help="contact frames and friction cones at the start",
                       description="Print n', the contact frames, v_f and the friction-cone edges of each contact at the start.")
    s.add_argument("file", metavar="FILE")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_geometry)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``synth`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    func: Callable[[argparse.Namespace], int] = args.func
    from .errors import SynthError

    try:
        return func(args)
    except SynthError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
