"""synth: velocity commands for compliant planar motions with Coulomb friction.

Configuration space ``(x, y, q = rho * phi)``, generalized damping control ``f = B (v_c - v_o)``,
after Rosell, Basañez and Suárez, with the errata of ``conventions.md``.
"""

from .cedge import CEdgeSection, c_edge_section, c_edge_tangent
from .contact import ContactGeometry, basic_contact, contact_geometries, contact_geometry
from .detect import detect_contacts
from .errors import IllPosedError, InfeasibleError, ProblemFileError, SolverError, SynthError
from .polygon import Polygon
from .problem import CommandSpec, ContactSpec, Pose, Problem, Uncertainty
from .problem_file import load_problem, make_problem

__version__ = "0.1.0"

__all__ = sorted([
    "CEdgeSection",
    "CommandSpec",
    "ContactGeometry",
    "ContactSpec",
    "IllPosedError",
    "InfeasibleError",
    "Polygon",
    "Pose",
    "Problem",
    "ProblemFileError",
    "SolverError",
    "SynthError",
    "Uncertainty",
    "__version__",
    "basic_contact",
    "c_edge_section",
    "c_edge_tangent",
    "contact_geometries",
    "contact_geometry",
    "detect_contacts",
    "load_problem",
    "make_problem",
])
