"""Physics engines as plants: synth's commands run on MuJoCo and Drake (optional extras).

synth's referee is its own rigid, quasi-static forward model. This package runs the same commands on
engines with inertia and compliant contact, to see whether synth's predictions survive that
(``docs/engines.md``):

- :mod:`synth.engines.convex`: exact convex decomposition of the polygons (engines collide convex shapes);
- :mod:`synth.engines.settings`, :mod:`synth.engines.world`: the engine-neutral model of a problem's world
  (pieces, friction per piece pair, the damping controller in joint coordinates, settings derived from the
  problem);
- :mod:`synth.engines.mujoco` (``pip install 'synth[mujoco]'``) and :mod:`synth.engines.drake`
  (``pip install 'synth[drake]'``): the plants, one module per engine, imported only when used;
- :mod:`synth.engines.crosscheck`: open-loop and closed-loop comparisons with synth's predictions
  (``synth.engines.crosscheck.crosscheck``, ``synth crosscheck``);
- :mod:`synth.engines.runs`: closed-loop runs of problems and tasks in an engine (the sweep's ``--plant``).

Availability: :func:`available` tells whether an engine's Python package can be found (without importing it);
:func:`require` imports the engine's plant module or raises :class:`EngineUnavailable` with the ``pip install``
that fixes it. Importing this package never imports an engine.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

from synth.errors import SynthError

#: Engine name -> (the Python package it needs, synth's extra that installs it, synth's plant module).
ENGINES: dict[str, tuple[str, str, str]] = {
    "mujoco": ("mujoco", "mujoco", "synth.engines.mujoco"),
    "drake": ("pydrake", "drake", "synth.engines.drake"),
}


class EngineError(SynthError):
    """A problem cannot be represented in an engine, or an engine run failed."""


class EngineUnavailable(EngineError, ImportError):
    """The engine's Python package is not installed (the message says which ``pip install`` fixes it)."""


def available(name: str) -> bool:
    """Whether engine ``name`` (``"mujoco"`` or ``"drake"``) can be imported (its package is found)."""
    if name not in ENGINES:
        return False
    return importlib.util.find_spec(ENGINES[name][0]) is not None


def available_engines() -> tuple[str, ...]:
    """The names of the engines whose packages are installed."""
    return tuple(n for n in ENGINES if available(n))


def require(name: str) -> ModuleType:
    """The plant module (``synth.engines.<name>``) of engine ``name``.

    Raises
    ------
    synth.InputError
        Unknown engine.
    EngineUnavailable
        Its package is not installed.
    """
    if name not in ENGINES:
        from synth.checks import check_choice

        check_choice(name, tuple(ENGINES), "engine")
    package, extra, module = ENGINES[name]
    if not available(name):
        raise EngineUnavailable(f"the {name} engine needs the {package!r} package: pip install 'synth[{extra}]'")
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise EngineUnavailable(f"the {name} engine's package {package!r} is installed but does not import "
                                f"({exc}); reinstall it: pip install --force-reinstall 'synth[{extra}]'") from exc


def version(name: str) -> str:
    """The installed version of engine ``name`` (raises :class:`EngineUnavailable` when it is absent)."""
    mod = require(name)
    return str(mod.engine_version())
