"""synth: velocity commands for compliant planar motions with Coulomb friction.

Configuration space ``(x, y, q = rho * phi)``, generalized damping control ``f = B (v_c - v_o)``,
after Rosell, Basañez and Suárez, with the errata of ``conventions.md``. The public API:

- problems: :func:`load_problem`, :func:`make_problem`, :class:`Problem`;
- geometry: :func:`contact_geometry`, :func:`contact_geometries`, :func:`c_edge_tangent`,
  :func:`c_edge_section`, :func:`detect_contacts` (CasADi versions in :mod:`synth.symbolic`);
- the referee: :func:`contact_state`, :func:`predict`;
- commands: :func:`closed_form_command`, :func:`synthesize`, :func:`margins`;
- execution: :func:`simulate`.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .cedge import CEdgeSection, c_edge_section, c_edge_tangent
    from .closed_form import closed_form_command
    from .command import Command, SolverInfo
    from .contact import ContactGeometry, basic_contact, contact_geometries, contact_geometry
    from .detect import detect_contacts
    from .errors import IllPosedError, InfeasibleError, InputError, ProblemFileError, SolverError, SynthError
    from .forward import Prediction, Solution, predict
    from .polygon import Polygon
    from .problem import CommandSpec, ContactSpec, Pose, Problem, Uncertainty
    from .problem_file import load_problem, make_problem
    from .robustness import Margins, margins
    from .simulation import SimulationResult, simulate
    from .state import ContactState, contact_state
    from .synthesis import synthesize

#: Where each public name lives; modules are imported on first use, so that ``import synth`` (and
#: ``synth --help``) stays fast and numpy, scipy, qpsolvers are loaded only when needed.
_LAZY = {
    "CEdgeSection": "cedge",
    "Command": "command",
    "CommandSpec": "problem",
    "ContactGeometry": "contact",
    "ContactSpec": "problem",
    "ContactState": "state",
    "IllPosedError": "errors",
    "InfeasibleError": "errors",
    "InputError": "errors",
    "Margins": "robustness",
    "Polygon": "polygon",
    "Pose": "problem",
    "Prediction": "forward",
    "Problem": "problem",
    "ProblemFileError": "errors",
    "SimulationResult": "simulation",
    "Solution": "forward",
    "SolverError": "errors",
    "SolverInfo": "command",
    "SynthError": "errors",
    "Uncertainty": "problem",
    "basic_contact": "contact",
    "c_edge_section": "cedge",
    "c_edge_tangent": "cedge",
    "closed_form_command": "closed_form",
    "contact_geometries": "contact",
    "contact_geometry": "contact",
    "contact_state": "state",
    "detect_contacts": "detect",
    "load_problem": "problem_file",
    "make_problem": "problem_file",
    "margins": "robustness",
    "predict": "forward",
    "simulate": "simulation",
    "synthesize": "synthesis",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'synth' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


__version__ = "0.1.0"

__all__ = [
    "CEdgeSection",
    "Command",
    "CommandSpec",
    "ContactGeometry",
    "ContactSpec",
    "ContactState",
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
    "detect_contacts",
    "load_problem",
    "make_problem",
    "margins",
    "predict",
    "simulate",
    "synthesize",
]
