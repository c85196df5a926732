"""The problem: polygons, friction, damping, start and goal, contacts, command and uncertainty.

A :class:`Problem` is what a problem file (``conventions.md``) describes. It is validated
once, when it is built by :func:`synth.load_problem`, so the math code can trust it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from .polygon import Polygon

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Pose:
    """Pose of {T} in {W}: position ``(x, y)`` [length] and orientation ``phi`` [rad]."""

    x: float
    y: float
    phi: float

    def generalized(self, rho: float) -> Array:
        """Generalized coordinates ``p = (x, y, q = rho * phi)``, shape ``(3,)`` [length]."""
        return np.array([self.x, self.y, rho * self.phi])

    @staticmethod
    def from_generalized(p: Array, rho: float) -> Pose:
        """Inverse of :meth:`generalized`."""
        return Pose(float(p[0]), float(p[1]), float(p[2]) / rho)


@dataclass(frozen=True)
class ContactSpec:
    """One basic contact, by the features involved.

    Type ``"B"``: mobile vertex ``mobile_index`` against edge ``fixed_index`` of fixed polygon
    ``fixed``. Type ``"A"``: mobile edge ``mobile_index`` against vertex ``fixed_index`` of fixed
    polygon ``fixed``. ``mu`` is the friction coefficient of this contact.
    """

    type: Literal["A", "B"]
    mobile_index: int
    fixed: int
    fixed_index: int
    mu: float

    def describe(self) -> str:
        """Short human-readable name, e.g. ``B: mobile vertex 0 / fixed[0] edge 2``."""
        if self.type == "B":
            return f"B: mobile vertex {self.mobile_index} / fixed[{self.fixed}] edge {self.fixed_index}"
        return f"A: mobile edge {self.mobile_index} / fixed[{self.fixed}] vertex {self.fixed_index}"

    def key(self) -> tuple[str, int, int, int]:
        """Identity of the contact, independent of its friction coefficient."""
        return (self.type, self.mobile_index, self.fixed, self.fixed_index)


@dataclass(frozen=True)
class CommandSpec:
    """Command magnitudes: ``speed = |v_t|`` and ``push = |v_f|`` [length/s]; ``beta`` weights the
    two friction-cone edges of a two-contact command (Prop. 8)."""

    speed: float = 1.0
    push: float = 1.0
    beta: tuple[float, float] = (1.0, 1.0)


@dataclass(frozen=True)
class Uncertainty:
    """Uncertainty set.

    ``mu``: friction interval ``(lo, hi)`` or ``None`` (nominal only); ``normal_angle``: bound on
    the rotation of every contact normal [rad]; ``position``: bound on the displacement of every
    contact point along its contact edge [length].
    """

    mu: tuple[float, float] | None = None
    normal_angle: float = 0.0
    position: float = 0.0

    def scaled(self, s: float, mu_nominal: float) -> Uncertainty:
        """The set shrunk (``s < 1``) or grown about the nominal values by factor ``s``."""
        mu = None
        if self.mu is not None:
            lo, hi = self.mu
            mu = (mu_nominal - s * (mu_nominal - lo), mu_nominal + s * (hi - mu_nominal))
        return Uncertainty(mu, s * self.normal_angle, s * self.position)


@dataclass(frozen=True)
class Problem:
    """A validated contact problem. Build it with :func:`synth.load_problem` or :func:`synth.make_problem`.

    Attributes
    ----------
    mobile : Polygon
        The mobile object, vertices in {T}.
    fixed : tuple of Polygon
        The fixed objects, vertices in {W}.
    mu : float
        Default friction coefficient.
    rho : float
        Radius of gyration used for ``q = rho * phi`` [length].
    rho_defaulted : bool
        True when ``rho`` was computed from the mobile polygon rather than given.
    damping : array, shape (3, 3)
        Symmetric positive definite damping matrix ``B`` in generalized coordinates.
    start, goal : Pose
        ``p1`` and ``p2``.
    contacts : tuple of ContactSpec
        The contacts to maintain (listed in the file or detected at the start).
    contacts_detected : bool
        True when ``contacts`` were detected rather than listed.
    command : CommandSpec
    uncertainty : Uncertainty or None
    """

    mobile: Polygon
    fixed: tuple[Polygon, ...]
    mu: float
    rho: float
    rho_defaulted: bool
    damping: Array
    start: Pose
    goal: Pose
    contacts: tuple[ContactSpec, ...]
    contacts_detected: bool = False
    command: CommandSpec = field(default_factory=CommandSpec)
    uncertainty: Uncertainty | None = None
    name: str = ""
    path: str = "<data>"

    @cached_property
    def size(self) -> float:
        """Characteristic length: the mobile polygon's diameter [length]."""
        return self.mobile.diameter

    @property
    def tol(self) -> float:
        """Geometric tolerance on gaps and edge parameters: ``1e-6 * size`` [length]."""
        return 1e-6 * self.size

    @property
    def p1(self) -> Array:
        """Start in generalized coordinates, shape ``(3,)``."""
        return self.start.generalized(self.rho)

    @property
    def p2(self) -> Array:
        """Goal in generalized coordinates, shape ``(3,)``."""
        return self.goal.generalized(self.rho)

    @property
    def isotropic_damping(self) -> float | None:
        """``b`` when ``B = b I``, else ``None``."""
        b = float(self.damping[0, 0])
        return b if np.allclose(self.damping, b * np.eye(3), rtol=0, atol=1e-15 * b) else None

    def with_contacts(self, contacts: tuple[ContactSpec, ...]) -> Problem:
        """Copy with other contacts (no re-validation of the gaps)."""
        from dataclasses import replace

        return replace(self, contacts=contacts, contacts_detected=False)


#: Largest condition number ``lambda_max(B) / lambda_min(B)`` accepted for the damping matrix: beyond it
#: ``B^-1`` has fewer than 8 correct digits in double precision.
MAX_DAMPING_CONDITION = 1e8


def damping_condition(B: Array) -> float:
    """``lambda_max(B) / lambda_min(B)`` of a symmetric positive definite ``B``."""
    ev = np.linalg.eigvalsh(np.asarray(B, dtype=float))
    return float(ev[-1] / ev[0])


def is_spd(B: Array) -> bool:
    """Whether ``B`` is symmetric positive definite (Cholesky succeeds, symmetric to 1e-12 relative)."""
    if B.shape != (3, 3) or not np.all(np.isfinite(B)):
        return False
    if not np.allclose(B, B.T, rtol=0, atol=1e-12 * float(np.max(np.abs(B)))):
        return False
    try:
        np.linalg.cholesky(B)
    except np.linalg.LinAlgError:
        return False
    return math.isfinite(float(np.linalg.cond(B))) and float(np.min(np.linalg.eigvalsh(B))) > 0
