r"""Physical units and the robot's view of generalized quantities: twists, wrenches and damping.

synth computes in generalized coordinates ``p = (x, y, q = rho phi)`` (``conventions.md``): velocities
``v = (v_x, v_y, v_q)`` [length/s] and generalized forces ``g = (F_x, F_y, F_q = tau / rho)`` [force]. A robot
takes a planar **twist** ``w = (v_x, v_y, omega)`` (``omega`` in rad/s) and measures a **wrench**
``f = (f_x, f_y, tau)``. With ``S = diag(1, 1, 1 / rho)``:

.. math::

    w = S v, \qquad g = S f, \qquad f \cdot w = g \cdot v \quad (\text{the same power}).

A damping law written by a robot engineer, ``f = D w`` (``D`` in N s/m for translation, N m s/rad for rotation,
N s/rad and N s off the diagonal), is in generalized coordinates ``g = S f = S D S v``, so

.. math::

    B = S D S: \quad B_{tt} = D_{tt}, \quad B_{tq} = D_{t\omega} / \rho, \quad B_{qt} = D_{\omega t} / \rho,
    \quad B_{qq} = D_{\omega\omega} / \rho^2 .

``B`` is symmetric positive definite exactly when ``D`` is (``S`` is diagonal and invertible). The twist and wrench
in the object's frame {T} rotate the translational part by ``R(phi)^T``; ``omega`` and ``tau`` are the same in both
frames (``tau`` is about the origin of {T}, the reference point).

The :class:`Units` of a problem (its optional ``[units]`` table) only label numbers: every result is the same with or
without them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from synth._types import Array
from synth.checks import check_choice, check_number, check_vector
from synth.errors import InputError

#: The frames a twist or a wrench can be expressed in: the world {W} or the object {T}.
FRAMES = ("world", "object")


@dataclass(frozen=True)
class Units:
    """The units of a problem's numbers (its ``[units]`` table): ``length`` (e.g. ``"m"``) and ``force`` (e.g.
    ``"N"``); ``None`` when not given (the problem's own, unnamed unit). Time is always in seconds and angles in
    radians."""

    length: str | None = None
    force: str | None = None

    def __post_init__(self) -> None:
        for name in ("length", "force"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, str) or not v.strip() or len(v) > 32):
                raise InputError(f"Units.{name} must be a short unit name such as 'm' or 'N' (1 to 32 characters) "
                                 f"or None, got {v!r}")

    @property
    def given(self) -> bool:
        """Whether any unit is named."""
        return self.length is not None or self.force is not None

    def of(self, quantity: str) -> str:
        """The unit of ``quantity`` as text: ``length``, ``velocity``, ``force``, ``torque``, ``damping``, ``time``,
        ``angle`` or ``angular velocity`` (unnamed units are spelled ``length`` and ``force``)."""
        L = self.length or "length"
        F = self.force or "force"
        table = {"length": L, "velocity": f"{L}/s", "force": F, "torque": f"{F} {L}", "damping": f"{F} s/{L}",
                 "time": "s", "angle": "rad", "angular velocity": "rad/s"}
        if quantity not in table:
            raise InputError(f"quantity must be one of {', '.join(table)}, got {quantity!r}")
        return table[quantity]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``length``, ``force`` (None when not named), ``time`` (``"s"``), ``angle`` (``"rad"``)."""
        return {"length": self.length, "force": self.force, "time": "s", "angle": "rad"}


def _rho(rho: Any) -> float:
    return check_number(rho, "rho", 0.0, lo_open=True, why="the radius of gyration [length]")


def twist(v: Any, rho: float, phi: float = 0.0, frame: str = "world") -> Array:
    """The planar twist ``(v_x, v_y, omega)`` of a generalized velocity ``v = (v_x, v_y, v_q)``.

    ``omega = v_q / rho`` [rad/s]; ``(v_x, v_y)`` is the velocity of the origin of {T} [length/s], in {W}
    (``frame="world"``) or in {T} at orientation ``phi`` [rad] (``frame="object"``: ``R(phi)^T (v_x, v_y)``).
    Shape ``(3,)``.
    """
    v = check_vector(v, "v")
    r = _rho(rho)
    check_choice(frame, FRAMES, "frame")
    vx, vy = float(v[0]), float(v[1])
    if frame == "object":
        phi = check_number(phi, "phi")
        c, s = math.cos(phi), math.sin(phi)
        vx, vy = c * vx + s * vy, -s * vx + c * vy
    return np.array([vx, vy, float(v[2]) / r])


def wrench(g: Any, rho: float, phi: float = 0.0, frame: str = "world") -> Array:
    """The wrench ``(f_x, f_y, tau)`` of a generalized force ``g = (F_x, F_y, F_q = tau / rho)``.

    ``tau = rho F_q`` [force length] about the origin of {T}; ``(f_x, f_y)`` [force] in {W} or, with
    ``frame="object"``, in {T} at orientation ``phi``. Shape ``(3,)``.
    """
    g = check_vector(g, "g")
    r = _rho(rho)
    check_choice(frame, FRAMES, "frame")
    fx, fy = float(g[0]), float(g[1])
    if frame == "object":
        phi = check_number(phi, "phi")
        c, s = math.cos(phi), math.sin(phi)
        fx, fy = c * fx + s * fy, -s * fx + c * fy
    return np.array([fx, fy, r * float(g[2])])


def generalized_damping(D: Any, rho: float) -> Array:
    """``B = S D S`` (module docstring): the damping matrix in ``(x, y, q)`` of a physical damping matrix ``D``
    (shape (3, 3), mapping the twist ``(v_x, v_y, omega)`` to the wrench ``(f_x, f_y, tau)``)."""
    D = np.asarray(D, dtype=float)
    if D.shape != (3, 3):
        raise InputError(f"D must be a 3x3 matrix, got shape {D.shape}")
    s = np.array([1.0, 1.0, 1.0 / _rho(rho)])
    return np.asarray(s[:, None] * D * s[None, :], dtype=float)


def physical_damping(B: Any, rho: float) -> Array:
    """The inverse of :func:`generalized_damping`: ``D = S^-1 B S^-1``, shape (3, 3)."""
    B = np.asarray(B, dtype=float)
    if B.shape != (3, 3):
        raise InputError(f"B must be a 3x3 matrix, got shape {B.shape}")
    s = np.array([1.0, 1.0, _rho(rho)])
    return np.asarray(s[:, None] * B * s[None, :], dtype=float)


def twist_dict(v: Any, rho: float, phi: float, frame: str) -> dict[str, float]:
    """:func:`twist` as JSON: ``{"v_x", "v_y", "omega_rad_s"}``."""
    w = twist(v, rho, phi, frame)
    return {"v_x": float(w[0]), "v_y": float(w[1]), "omega_rad_s": float(w[2])}


def wrench_dict(g: Any, rho: float, phi: float, frame: str) -> dict[str, float]:
    """:func:`wrench` as JSON: ``{"f_x", "f_y", "tau"}``."""
    f = wrench(g, rho, phi, frame)
    return {"f_x": float(f[0]), "f_y": float(f[1]), "tau": float(f[2])}
