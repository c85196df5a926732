"""One basic contact at a configuration: C-face line, gap, contact frame and friction cone.

Paper sections 2.1 and 3.2 (eqs. 1-3 and 6-9) with the conventions of ``conventions.md``:
``n`` points from the fixed object into the mobile one, ``r = (x, y) - c`` runs from the contact
point to the reference point, and the friction cone is built from the *unnormalized*
``n' = (n_x, n_y, n_q / rho)`` (the printed paper uses ``n_hat``; see the errata).

All vectors in generalized coordinates ``(x, y, q)`` are shape ``(3,)``; lengths in the
problem's unit; angles in radians.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from synth._types import Array, Vec3
from synth.checks import check_index, check_instance, check_number, show
from synth.errors import InputError
from synth.model.kinds import KINDS
from synth.model.kinds import kind as kind_of
from synth.model.polygon import Polygon
from synth.model.problem import MU_MAX, ContactSpec, Pose, Problem, check_pose, check_problem, check_rho, check_spec


def _unit(v: Array) -> Array:
    return v / float(np.linalg.norm(v))


class ContactScalars(NamedTuple):
    """The contact's data as plain floats (for the hot paths): normal, lever arm, contact point,
    ``rho``, ``mu``, ``n_q`` and ``v_q``."""

    nx: float
    ny: float
    rx: float
    ry: float
    cx: float
    cy: float
    rho: float
    mu: float
    nq: float
    vq: float

    @property
    def n_prime(self) -> tuple[float, float, float]:
        """``(n_x, n_y, n_q / rho)``."""
        return (self.nx, self.ny, self.nq / self.rho)

    @property
    def v_f(self) -> tuple[float, float, float]:
        """``(n_y, -n_x, v_q / rho)``."""
        return (self.ny, -self.nx, self.vq / self.rho)

    @property
    def t_r(self) -> tuple[float, float, float]:
        """``(-r_y, r_x, rho)``."""
        return (-self.ry, self.rx, self.rho)


@dataclass(frozen=True)
class ContactGeometry:
    """Geometry of one basic contact at one configuration.

    Attributes
    ----------
    type : str
        The kind's name (:data:`synth.model.kinds.KINDS`).
    n : array (2,)
        Unit contact normal in {W}, from the fixed object into the mobile one.
    psi : float
        Orientation of ``n`` in {W} (``psi_W``) [rad].
    D : float
        Distance term of the ruling line ``n . (x, y) = D`` (eqs. 1-3) [length].
    gap : float
        ``g = n . (x, y) - D``: zero on the C-face, positive when separated [length].
    c : array (2,)
        Contact point in {W}: the mobile vertex (type B) or the fixed vertex (type A).
    r : array (2,)
        ``(x, y) - c`` [length].
    edge_param : float
        Position of the contact point along its contact edge, 0 at its first vertex and 1 at
        its second; inside the edge when in ``[0, 1]``.
    edge_length : float
        Length of the contact edge [length].
    rho, mu : float
    """

    type: str
    n: Array
    psi: float
    D: float
    gap: float
    c: Array
    r: Array
    edge_param: float
    edge_length: float
    rho: float
    mu: float

    @cached_property
    def scalars(self) -> ContactScalars:
        """The contact as plain floats (computed once per instance)."""
        nx, ny = float(self.n[0]), float(self.n[1])
        rx, ry = float(self.r[0]), float(self.r[1])
        return ContactScalars(nx, ny, rx, ry, float(self.c[0]), float(self.c[1]), float(self.rho), float(self.mu),
                              nx * ry - ny * rx, nx * rx + ny * ry)

    @property
    def n_q(self) -> float:
        """``n_q = n_x r_y - n_y r_x``: torque of a unit normal force at ``c`` [length]."""
        return float(self.n[0] * self.r[1] - self.n[1] * self.r[0])

    @property
    def v_q(self) -> float:
        """``v_q = n_x r_x + n_y r_y``: torque of a unit tangential force along ``t`` [length]."""
        return float(self.n[0] * self.r[0] + self.n[1] * self.r[1])

    @property
    def t(self) -> Array:
        """Physical tangent ``(n_y, -n_x)``, shape (2,)."""
        return np.array([self.n[1], -self.n[0]])

    @property
    def n_prime(self) -> Array:
        """Unnormalized generalized normal ``n' = (n_x, n_y, n_q / rho)`` = grad of the gap in (x, y, q)."""
        return np.array([self.n[0], self.n[1], self.n_q / self.rho])

    @property
    def n_hat(self) -> Array:
        """Unit generalized normal ``n' / |n'|`` (eq. 6)."""
        return _unit(self.n_prime)

    @property
    def t_r(self) -> Array:
        """Pure rotation about the contact point, unnormalized: ``(-r_y, r_x, rho)`` (eq. 7)."""
        return np.array([-self.r[1], self.r[0], self.rho])

    @property
    def t_p(self) -> Array:
        """Unit vector completing the right-handed frame ``[t_r, t_p, n_hat]``: ``n_hat x t_r_hat``."""
        return np.cross(self.n_hat, _unit(self.t_r))

    @property
    def t_s(self) -> Array:
        """Pure sliding ``(n_y, -n_x, 0)`` (eq. 8), unit."""
        return np.array([self.n[1], -self.n[0], 0.0])

    @property
    def t_q(self) -> Array:
        """Unit vector completing the right-handed frame ``[t_q, t_s, n_hat]``: ``t_s x n_hat``;
        its q-component is positive."""
        return np.cross(self.t_s, self.n_hat)

    @property
    def v_f(self) -> Array:
        """Generalized friction vector ``(n_y, -n_x, v_q / rho)`` (eq. 9).

        The generalized force of a unit tangential force along ``t``; ``v_f . v`` is the sliding
        speed along ``t`` of the mobile object's material point at ``c``.
        """
        return np.array([self.n[1], -self.n[0], self.v_q / self.rho])

    def cone_edge(self, sense: int, *, mu: float | None = None, normalized_normal: bool = False) -> Array:
        """Unit friction-cone edge ``unit(n' + sense * mu * v_f)``; ``sense`` is +1 or -1.

        ``normalized_normal=True`` builds it from ``n_hat`` as the printed paper does (erratum).
        """
        if sense not in (1, -1) or isinstance(sense, bool):
            raise InputError(f"sense = {show(sense)}; valid: 1, -1 (the + and - edges of the friction cone)")
        m = self.mu if mu is None else check_number(mu, "mu", 0.0)
        base = self.n_hat if normalized_normal else self.n_prime
        return _unit(base + sense * m * self.v_f)

    @property
    def e_plus(self) -> Array:
        """``unit(n' + mu v_f)``: the reaction of a contact sliding with ``v_f . v < 0``."""
        return self.cone_edge(+1)

    @property
    def e_minus(self) -> Array:
        """``unit(n' - mu v_f)``: the reaction of a contact sliding with ``v_f . v > 0``."""
        return self.cone_edge(-1)

    @property
    def ne_plus(self) -> float:
        """``n' . e_plus``; ``<= 0`` makes sliding with ``v_f . v < 0`` ill-posed."""
        return float(self.n_prime @ self.e_plus)

    @property
    def ne_minus(self) -> float:
        """``n' . e_minus``; ``<= 0`` makes sliding with ``v_f . v > 0`` ill-posed."""
        return float(self.n_prime @ self.e_minus)

    def inside_edge(self, tol: float) -> bool:
        """Whether the contact point lies on its contact edge segment, within ``tol >= 0`` [length]."""
        if not (type(tol) is float and 0.0 <= tol < math.inf):
            check_number(tol, "tol", 0.0)
        slack = tol / self.edge_length
        return -slack <= self.edge_param <= 1.0 + slack


def face_line(mobile: Polygon, fixed: Polygon, kind: str, mobile_index: int, fixed_index: int,
              phi: float) -> tuple[Array, float]:
    """Ruling line of the C-face at orientation ``phi``: ``n(phi) . (x, y) = D(phi)`` (eq. 3), from the contact's
    kind (:meth:`synth.model.kinds.ContactKind.line`; type B eq. 2, type A eq. 1).

    Returns
    -------
    n : array (2,)
    D : float
    """
    return KINDS[kind].line(mobile, fixed, mobile_index, fixed_index, phi)


def gap_and_normal(problem: Problem, spec: ContactSpec, x: float, y: float, phi: float) -> tuple[float, Vec3]:
    """The gap ``n . (x, y) - D`` [length] and the generalized normal ``n'`` of contact ``spec`` at pose
    ``(x, y, phi)``, as plain floats (what a Newton projection onto the C-face needs)."""
    nx, ny, D, cx, cy, *_ = KINDS[spec.type].floats(problem.mobile, problem.fixed[spec.fixed], spec.mobile_index,
                                                    spec.fixed_index, x, y, phi)
    rx, ry = x - cx, y - cy
    return nx * x + ny * y - D, (nx, ny, (nx * ry - ny * rx) / problem.rho)


def basic_contact(mobile: Polygon, fixed: Polygon, kind: str, mobile_index: int,
                  fixed_index: int, pose: Pose, rho: float, mu: float) -> ContactGeometry:
    """Geometry of one basic contact at ``pose``.

    Parameters
    ----------
    mobile : Polygon
        Mobile polygon in {T}.
    fixed : Polygon
        The fixed polygon involved, in {W}.
    kind : str
        Contact type, a name of :data:`synth.model.kinds.KINDS` (``"A"`` or ``"B"``).
    mobile_index : int
        Mobile vertex (B) or mobile edge (A).
    fixed_index : int
        Fixed edge (B) or fixed vertex (A).
    pose : Pose
        Configuration of {T}.
    rho : float
        Radius of gyration [length].
    mu : float
        Friction coefficient.
    """
    check_instance(mobile, Polygon, "mobile")
    check_instance(fixed, Polygon, "fixed")
    kind_of(kind, "kind")
    check_index(mobile_index, mobile.n, "mobile_index")
    check_index(fixed_index, fixed.n, "fixed_index")
    check_pose(pose)
    check_rho(rho)
    check_number(mu, "mu", 0.0, MU_MAX)
    return _basic_contact(mobile, fixed, kind, mobile_index, fixed_index, pose, rho, mu)


def _basic_contact(mobile: Polygon, fixed: Polygon, kind: str, mobile_index: int,
                   fixed_index: int, pose: Pose, rho: float, mu: float) -> ContactGeometry:
    """:func:`basic_contact` without the argument checks (the control-rate path: the instance's fields are filled
    as the frozen dataclass's ``__init__`` fills them, without its per-field ``object.__setattr__``)."""
    x, y, phi = pose.x, pose.y, pose.phi
    nx, ny, D, cx, cy, ax, ay, bx, by = KINDS[kind].floats(mobile, fixed, mobile_index, fixed_index, x, y, phi)
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    s = ((cx - ax) * dx + (cy - ay) * dy) / L2
    rx, ry = x - cx, y - cy
    rho, mu = float(rho), float(mu)
    fields: dict[str, Any] = {
              "type": kind, "n": np.array((nx, ny)), "psi": math.atan2(ny, nx), "D": D, "gap": nx * x + ny * y - D,
              "c": np.array((cx, cy)), "r": np.array((rx, ry)), "edge_param": s, "edge_length": math.sqrt(L2),
              "rho": rho, "mu": mu,
              "scalars": ContactScalars(nx, ny, rx, ry, cx, cy, rho, mu, nx * ry - ny * rx, nx * rx + ny * ry)}
    if _DIRECT:
        g = _new(ContactGeometry)
        _setattr(g, "__dict__", fields)
        return g
    del fields["scalars"]
    g = ContactGeometry(**fields)
    g.__dict__["scalars"] = ContactScalars(nx, ny, rx, ry, cx, cy, rho, mu, nx * ry - ny * rx, nx * rx + ny * ry)
    return g


_new = object.__new__
_setattr = object.__setattr__
#: Whether :class:`ContactGeometry` is a plain frozen dataclass with exactly the fields ``_basic_contact`` fills (then
#: it fills the instance's ``__dict__`` directly).
_DIRECT = (tuple(f.name for f in dataclasses.fields(ContactGeometry)) == (
    "type", "n", "psi", "D", "gap", "c", "r", "edge_param", "edge_length", "rho", "mu")
    and not hasattr(ContactGeometry, "__slots__") and not hasattr(ContactGeometry, "__post_init__"))


def contact_geometry(problem: Problem, spec: ContactSpec, pose: Pose | None = None) -> ContactGeometry:
    """Geometry of contact ``spec`` of ``problem`` at ``pose`` (default: the start).

    Raises :class:`~synth.errors.InputError` for a spec whose features are not in the polygons or a pose
    that is not finite (cheap checks: this runs at every control step).
    """
    if pose is None:
        pose = problem.start if isinstance(problem, Problem) else check_problem(problem).start
    if not (type(spec) is ContactSpec and type(pose) is Pose and isinstance(problem, Problem)
            and spec.fixed < len(problem.fixed) and spec.mobile_index < problem.mobile.n
            and spec.fixed_index < problem.fixed[spec.fixed].n and math.isfinite(pose.x + pose.y + pose.phi)):
        check_problem(problem)
        check_spec(problem, spec)
        check_pose(pose)
    return _basic_contact(problem.mobile, problem.fixed[spec.fixed], spec.type, spec.mobile_index,
                          spec.fixed_index, pose, problem.rho, spec.mu)


def contact_geometries(problem: Problem, pose: Pose | None = None) -> list[ContactGeometry]:
    """Geometry of every contact of ``problem`` at ``pose`` (default: the start), in file order."""
    check_problem(problem)
    return [contact_geometry(problem, s, pose) for s in problem.contacts]
