"""synth: velocity commands for compliant planar motions with Coulomb friction.

Configuration space ``(x, y, q = rho * phi)``, generalized damping control ``f = B (v_c - v_o)``,
after Rosell, Basañez and Suárez, with the errata of ``conventions.md``. The public API:

- problems: :func:`load_problem`, :func:`make_problem`, :class:`Problem`;
- geometry: :func:`contact_geometry`, :func:`contact_geometries`, :func:`c_edge_tangent`,
  :func:`c_edge_section`, :func:`detect_contacts` (CasADi versions in :mod:`synth.geometry.symbolic`);
- the referee: :func:`contact_state`, :func:`predict`;
- commands: :func:`closed_form_command`, :func:`synthesize`, :func:`margins`, and :class:`Controller` (the
  command at a measured pose, at servo rate);
- execution: :func:`simulate`; on a physics engine (MuJoCo, Drake; optional extras): :func:`crosscheck`.
"""

from typing import TYPE_CHECKING, Any

from synth._version import __version__

if TYPE_CHECKING:
    from synth.analysis.simulation import SimulationResult, simulate
    from synth.certify.margins import Margins, margins
    from synth.commands.closed_form import closed_form_command
    from synth.commands.controller import Controller
    from synth.commands.result import Command, SolverInfo
    from synth.commands.synthesize import synthesize
    from synth.engines.crosscheck import crosscheck
    from synth.errors import IllPosedError, InfeasibleError, InputError, ProblemFileError, SolverError, SynthError
    from synth.forward import predict
    from synth.forward.results import Prediction, Solution
    from synth.geometry.cedge import CEdgeSection, c_edge_section, c_edge_tangent
    from synth.geometry.contact import ContactGeometry, basic_contact, contact_geometries, contact_geometry
    from synth.geometry.detect import detect_contacts
    from synth.geometry.state import ContactState, contact_state
    from synth.io.problem_file import load_problem, make_problem
    from synth.io.problem_write import write_problem
    from synth.model.polygon import Polygon
    from synth.model.problem import CommandSpec, ContactSpec, Pose, Problem, Uncertainty

#: Where each public name lives; modules are imported on first use, so that ``import synth`` (and
#: ``synth --help``) stays fast and numpy, scipy, qpsolvers are loaded only when needed.
_LAZY = {
    "CEdgeSection": "geometry.cedge",
    "Command": "commands.result",
    "CommandSpec": "model.problem",
    "ContactGeometry": "geometry.contact",
    "ContactSpec": "model.problem",
    "ContactState": "geometry.state",
    "Controller": "commands.controller",
    "IllPosedError": "errors",
    "InfeasibleError": "errors",
    "InputError": "errors",
    "Margins": "certify.margins",
    "Polygon": "model.polygon",
    "Pose": "model.problem",
    "Prediction": "forward.results",
    "Problem": "model.problem",
    "ProblemFileError": "errors",
    "SimulationResult": "analysis.simulation",
    "Solution": "forward.results",
    "SolverError": "errors",
    "SolverInfo": "commands.result",
    "SynthError": "errors",
    "Uncertainty": "model.problem",
    "basic_contact": "geometry.contact",
    "c_edge_section": "geometry.cedge",
    "c_edge_tangent": "geometry.cedge",
    "closed_form_command": "commands.closed_form",
    "contact_geometries": "geometry.contact",
    "contact_geometry": "geometry.contact",
    "contact_state": "geometry.state",
    "crosscheck": "engines.crosscheck",
    "detect_contacts": "geometry.detect",
    "load_problem": "io.problem_file",
    "make_problem": "io.problem_file",
    "margins": "certify.margins",
    "predict": "forward",
    "simulate": "analysis.simulation",
    "synthesize": "commands.synthesize",
    "write_problem": "io.problem_write",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f"synth.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'synth' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)



__all__ = [
    "CEdgeSection",
    "Command",
    "CommandSpec",
    "ContactGeometry",
    "ContactSpec",
    "ContactState",
    "Controller",
    "IllPosedError",
    "InfeasibleError",
    "InputError",
    "Margins",
    "Polygon",
    "Pose",
    "Prediction",
    "Problem",
    "ProblemFileError",
    "SimulationResult",
    "Solution",
    "SolverError",
    "SolverInfo",
    "SynthError",
    "Uncertainty",
    "__version__",
    "basic_contact",
    "c_edge_section",
    "c_edge_tangent",
    "closed_form_command",
    "contact_geometries",
    "contact_geometry",
    "contact_state",
    "crosscheck",
    "detect_contacts",
    "load_problem",
    "make_problem",
    "margins",
    "predict",
    "simulate",
    "synthesize",
    "write_problem",
]
