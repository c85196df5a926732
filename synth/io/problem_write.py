"""Writing a :class:`~synth.model.problem.Problem` back to a problem file (TOML, ``docs/problem-format.md``).

:func:`write_problem` writes what :func:`synth.load_problem` reads back into an equal problem: every number as its
shortest exact ``repr``, detected contacts and a defaulted ``rho`` left out (they are found again the same way), the
damping as ``B`` in ``(x, y, q)`` (a physical ``damping`` table is converted when read, so it is written converted),
``[units]`` kept. The file is written atomically.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from synth.errors import InputError
from synth.io.outputs import atomic_write
from synth.model.problem import Pose, Problem, check_problem


def _num(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):  # a validated problem has none
        raise ValueError(f"cannot write the non-finite number {x!r} to TOML")
    return repr(x)


def _str(text: str) -> str:
    return json.dumps(text)  # a JSON string is a TOML basic string


def _pairs(vertices: Any) -> str:
    return "[" + ", ".join(f"[{_num(x)}, {_num(y)}]" for x, y in np.asarray(vertices, dtype=float)) + "]"


def _pose(name: str, pose: Pose) -> list[str]:
    return [f"[{name}]", f"x = {_num(pose.x)}", f"y = {_num(pose.y)}", f"phi = {_num(pose.phi)}", ""]


def problem_toml(problem: Problem) -> str:
    """The problem file of ``problem`` as TOML text (module docstring)."""
    p = check_problem(problem)
    out = [f"# written by synth.write_problem from {p.path}", f"name = {_str(p.name)}", f"mu = {_num(p.mu)}"]
    if not p.rho_defaulted:
        out.append(f"rho = {_num(p.rho)}")
    b = p.isotropic_damping
    if b is not None and np.array_equal(p.damping, b * np.eye(3)):
        out.append(f"damping = {_num(b)}")
    else:
        out.append("damping = [" + ", ".join("[" + ", ".join(_num(x) for x in row) + "]"
                                             for row in np.asarray(p.damping)) + "]   # B in (x, y, q)")
    out.append("")
    if p.units.given:
        out.append("[units]")
        out += [f"{k} = {_str(v)}" for k, v in (("length", p.units.length), ("force", p.units.force)) if v is not None]
        out.append("")
    out += ["[mobile]", f"vertices = {_pairs(p.mobile.vertices)}", ""]
    for f in p.fixed:
        out += ["[[fixed]]", f"vertices = {_pairs(f.vertices)}", ""]
    out += _pose("start", p.start) + _pose("goal", p.goal)
    if not p.contacts_detected:
        for c in p.contacts:
            d = c.to_dict()
            out.append("[[contacts]]")
            out += [f"{k} = {_str(v) if isinstance(v, str) else _num(v) if k == 'mu' else v}"
                    for k, v in d.items() if k not in ("label", "mu")]
            if c.mu != p.mu:
                out.append(f"mu = {_num(c.mu)}")
            out.append("")
    cmd = p.command
    out += ["[command]", f"speed = {_num(cmd.speed)}", f"push = {_num(cmd.push)}",
            f"beta = [{_num(cmd.beta[0])}, {_num(cmd.beta[1])}]", ""]
    u = p.uncertainty
    if u is not None:
        out.append("[uncertainty]")
        if u.mu is not None:
            out.append(f"mu = [{_num(u.mu[0])}, {_num(u.mu[1])}]")
        out += [f"normal_angle = {_num(u.normal_angle)}", f"position = {_num(u.position)}", ""]
    return "\n".join(out).rstrip() + "\n"


def write_problem(problem: Problem, path: str | Path) -> Path:
    """Write ``problem`` as a problem file at ``path`` (atomically); returns the path. Loading it gives an equal
    problem (module docstring).

    Raises
    ------
    InputError
        When ``problem`` is not a Problem, ``path`` is not a path, names a directory or lies in a directory that
        does not exist.
    """
    text = problem_toml(problem)
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(f"write_problem: path must be a file path (str or pathlib.Path), got {type(path).__name__} "
                         f"{path!r}")
    out = Path(path)
    if out.is_dir():
        raise InputError(f"write_problem: {out} is a directory; give the path of the .toml file to write")
    if not out.parent.is_dir():
        raise InputError(f"write_problem: {out}: the directory {out.parent} does not exist; create it first")
    atomic_write(out, text)
    return out
