"""The pieces of the ``synth`` command line around its subcommands: the argument types (each parses one option's text
or fails with a one-line message naming what would be valid; argparse turns it into exit status 2), the help format
and the exit statuses, the wall clock of a run, and the quieting of Dask's loggers."""

from __future__ import annotations

import argparse
import os
import re
import time
from collections.abc import Callable
from typing import Any

#: When the command line was imported (the fallback of :func:`elapsed`).
_T0 = time.perf_counter()


def elapsed() -> float:
    """Seconds since this process started (Linux ``/proc``; elsewhere since the command line was imported): the
    wall time a person waited, start-up included."""
    try:
        with open("/proc/self/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime", encoding="ascii") as fh:
            up = float(fh.read().split()[0])
        return max(0.0, up - int(fields[19]) / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError, AttributeError):
        return time.perf_counter() - _T0


def _quiet_dask_logs() -> None:
    """Silence distributed's loggers: they log a lost connection with tracebacks, the command says it in one line."""
    import contextlib
    import logging

    with contextlib.suppress(ImportError):
        import distributed  # noqa: F401 - creates and configures its loggers
    for name in ["distributed", *logging.root.manager.loggerDict]:
        if name == "distributed" or name.startswith("distributed."):
            logging.getLogger(name).setLevel(logging.CRITICAL)


def _parse_vec(text: str, what: str) -> Any:
    import numpy as np

    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not all(np.isfinite(parts)):
        from synth.errors import SynthError

        raise SynthError(f"{what} must be three finite numbers VX,VY,VQ separated by commas, got {text!r}")
    return np.array(parts)


def _velocity_arg(text: str) -> Any:
    """Parse ``--velocity VX,VY,VQ`` (an argparse type)."""
    from synth.errors import SynthError

    try:
        return _parse_vec(text, "--velocity")
    except SynthError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _triple_arg(text: str) -> Any:
    """Parse ``DX,DY,DPHI`` (an argparse type): three finite non-negative numbers."""
    import math

    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not all(math.isfinite(x) and x >= 0 for x in parts):
        raise argparse.ArgumentTypeError(f"must be three finite numbers >= 0 DX,DY,DPHI separated by commas, "
                                         f"got {text!r}")
    return tuple(parts)


def _scales_arg(text: str) -> Any:
    """Parse ``--scales 0.5,1,2`` (an argparse type): numbers in (0, 1000]."""
    import math

    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        parts = []
    if not parts or not all(math.isfinite(x) and 0 < x <= 1e3 for x in parts):
        raise argparse.ArgumentTypeError(f"must be numbers in (0, 1000] separated by commas, got {text!r}")
    return tuple(parts)


def _velocity_text_arg(text: str) -> str:
    """Check ``--velocity VX,VY,VQ`` and keep it as text (an argparse type; ``cmd_simulate`` parses it)."""
    _velocity_arg(text)
    return text


def _dt_arg(text: str) -> float:
    """Parse ``--dt`` (an argparse type): a finite control period > 0 [s]."""
    import math

    try:
        dt = float(text)
    except ValueError:
        dt = math.nan
    if not (math.isfinite(dt) and dt > 0):
        raise argparse.ArgumentTypeError(f"must be a finite control period > 0 [s], got {text!r}")
    return dt


def _count_arg(lo: int, hi: int | None, what: str) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]`` (no upper bound when ``hi`` is None)."""

    def parse(text: str) -> int:
        try:
            k = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer ({what}), got {text!r}") from None
        if k < lo or (hi is not None and k > hi):
            valid = f"{lo}..{hi}" if hi is not None else f">= {lo}"
            raise argparse.ArgumentTypeError(f"{k} is out of range: valid {valid} ({what})")
        return k

    return parse


def _samples_arg(text: str) -> int:
    """Parse ``--samples`` (an argparse type): 1 to ``synth.analysis.sweep.MAX_SAMPLES``."""
    from synth.analysis.sweep import MAX_SAMPLES

    return _count_arg(1, MAX_SAMPLES, "the number of sampled worlds; beyond it the 95% intervals are within "
                      "+-0.3%")(text)


def _max_steps_arg(text: str) -> int:
    """Parse ``--max-steps`` (an argparse type): 1 to ``synth.analysis.simulation.MAX_STEPS``."""
    from synth.analysis.simulation import MAX_STEPS

    return _count_arg(1, MAX_STEPS, "control steps")(text)


def _processes_arg(text: str) -> int:
    """Parse ``--workers`` / ``--jobs`` (an argparse type): 1 to ``synth.checks.MAX_PROCESSES``."""
    from synth.checks import MAX_PROCESSES

    return _count_arg(1, MAX_PROCESSES, "worker processes")(text)


def _methods_arg(text: str) -> str:
    """Check ``--methods closed-form,qp`` (an argparse type): one or both methods, each once; returned as
    comma-separated text without spaces."""
    valid = ("closed-form", "qp")
    parts = [m.strip() for m in text.split(",")]
    if not text.strip() or any(m not in valid for m in parts) or len(set(parts)) != len(parts):
        raise argparse.ArgumentTypeError(f"must be one or both of {', '.join(valid)}, comma-separated, each once, "
                                         f"got {text!r}")
    return ",".join(parts)


#: A Dask scheduler address: ``[tcp|tls|ucx|ws|wss://]host[:port]``, host a name, an IPv4 or a bracketed IPv6.
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_-]+(?:\.[A-Za-z0-9_-]+)*)"
                      r"(?::(?P<port>[0-9]{1,5}))?/?$")


def _scheduler_arg(text: str) -> str:
    """Check ``--scheduler ADDRESS`` (an argparse type): the syntax of a Dask scheduler address (whether it can be
    reached is found out when connecting)."""
    m = _ADDRESS.match(text)
    if m is None or (m.group("port") is not None and not 1 <= int(m.group("port")) <= 65535):
        raise argparse.ArgumentTypeError(f"must be a scheduler address such as tcp://127.0.0.1:8786 or "
                                         f"host:8786 (port 1..65535), got {text!r}")
    return text


EXIT_STATUS = """exit status:
  0  success: the command's predicted outcome is unique and in the desired modes (command, margins: every
     command; predict: a unique outcome; simulate, task: the goal was reached; check, compare: every file ok)
  1  bad input or a failed solve (the message names the file, field or option)
  2  usage error
  3  a result was computed but is not guaranteed (ambiguous outcome, other modes, no solution, goal not
     reached); the output still shows it"""


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Help with every option's default shown (``(default: ...)``, unless the help text says it, or the default is
    None or False, which mean "not given"), and the description and epilog kept as written (the exit statuses)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if "default" in text or action.default in (None, False, argparse.SUPPRESS) or not action.option_strings:
            return text
        return super()._get_help_string(action)

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("exit status:"):
            return super()._fill_text(text, width, indent)  # RawDescription: kept as written
        return argparse.HelpFormatter._fill_text(self, text, width, indent)


class _Parser(argparse.ArgumentParser):
    """An argument parser that reads ``-1,0,0`` (a negative first component) as a value, not as an option."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse treats an argument that starts with "-" as an option unless this pattern matches it; synth has no
        # option that starts with a digit, so "-1", "-.5,0,0" and "-inf,0,0" are values (a vector's type then checks it)
        self._negative_number_matcher = re.compile(r"^-(?:[0-9]|\.[0-9]|inf|nan)", re.IGNORECASE)
