"""The desired motion toward the goal and the modes it asks of each contact (Props. 5 and 7).

One contact (Prop. 5, with the eq. 12 erratum: ``p_aux`` by rotation about the contact point): ``v_t`` is
``speed * unit(alpha_r t_r + alpha_s t_s)``. Two contacts (Prop. 7): the C-edge tangent toward the goal.
Each contact's desired mode follows from the sliding speed ``v_f . v_t`` of its material point.
"""

from __future__ import annotations

import math

import numpy as np

from synth._types import Array, Vec3
from synth.errors import IllPosedError
from synth.geometry.cedge import c_edge_direction
from synth.geometry.contact import ContactGeometry, ContactScalars

#: Relative sliding speed below which a contact's desired mode is "stick".
STICK_REL_TOL = 1e-9


def desired_velocity_floats(contacts: tuple[ContactGeometry, ...], p1: Vec3, p2: Vec3, speed: float, *,
                       paper_literal: bool = False, tol: float = 1e-12) -> Vec3:
    """:func:`desired_velocity` on plain-float 3-tuples (the hot path)."""
    return desired_velocity_scalars(tuple([g.scalars for g in contacts]), p1, p2, speed, paper_literal=paper_literal,
                                    tol=tol)


def desired_velocity_scalars(gs: tuple[ContactScalars, ...], p1: Vec3, p2: Vec3, speed: float, *,
                             paper_literal: bool = False, tol: float = 1e-12) -> Vec3:
    """:func:`desired_velocity` from the contacts' :class:`~synth.geometry.contact.ContactScalars` ``gs`` on
    plain-float 3-tuples ``p1``, ``p2`` [length]; returns ``v_t`` as a 3-tuple [length/s] (the control-rate
    path: no :class:`ContactGeometry` needed)."""
    d = (p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2])
    dist = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if dist <= tol:
        raise IllPosedError(f"the start is already at the goal (|p2 - p1| = {dist:.3g}): there is no motion "
                            "to command")
    if len(gs) == 1:
        g = gs[0]
        rho = g.rho
        alpha_r = d[2] / rho
        ca, sa = math.cos(alpha_r), math.sin(alpha_r)
        cx, cy = (p1[0], p1[1]) if paper_literal else (g.cx, g.cy)
        rx, ry, nx, ny = g.rx, g.ry, g.nx, g.ny
        ax = cx + ca * rx - sa * ry
        ay = cy + sa * rx + ca * ry
        alpha_s = (p2[0] - ax) * ny - (p2[1] - ay) * nx
        w0, w1, w2 = -alpha_r * ry + alpha_s * ny, alpha_r * rx - alpha_s * nx, alpha_r * rho
        nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if nw <= tol:
            raise IllPosedError("the goal is reached neither by rotating about the contact point nor by "
                                "sliding (alpha_r t_r + alpha_s t_s = 0): it lies off the C-face's tangent plane")
        s = speed / nw
        return (s * w0, s * w1, s * w2)
    if len(gs) == 2:
        a, b = gs
        t = c_edge_direction((a.nx, a.ny, a.nq / a.rho), (b.nx, b.ny, b.nq / b.rho), d)
        return (speed * t[0], speed * t[1], speed * t[2])
    raise IllPosedError(f"the desired motion is defined for one or two contacts, not {len(gs)}")


def desired_velocity(contacts: tuple[ContactGeometry, ...], p1: Array, p2: Array, speed: float, *,
                     paper_literal: bool = False, tol: float = 1e-12) -> Array:
    """Desired motion ``v_t`` from configuration ``p1`` toward ``p2`` (Props. 5 and 7).

    One contact (Prop. 5): ``v_t = speed * unit(alpha_r t_r + alpha_s t_s)`` with
    ``alpha_r = (q2 - q1) / rho`` [rad], ``alpha_s = u_p . t_s``, ``u_p = (p2 - p_aux)_xy`` and
    ``p_aux_xy = c + R(alpha_r) r`` (rotation about the contact point; ``paper_literal=True`` uses
    the printed eq. 12, ``p1_xy + R(alpha_r) r``).
    Two contacts (Prop. 7): ``v_t = speed * unit(n'_i x n'_j)``, sense toward ``p2``.

    Parameters
    ----------
    contacts : tuple of ContactGeometry
        One or two contacts at ``p1``.
    p1, p2 : array (3,)
        Current and goal configurations ``(x, y, q)`` [length].
    speed : float
        ``|v_t|`` [length/s].
    paper_literal : bool
        Use the printed eq. 12 (rotation about the reference point).
    tol : float
        Distance to the goal below which the motion is ill-posed [length].

    Raises
    ------
    IllPosedError
        At the goal, with no or more than two contacts, or when the goal gives no direction.
    """
    v = desired_velocity_floats(contacts, (float(p1[0]), float(p1[1]), float(p1[2])),
                           (float(p2[0]), float(p2[1]), float(p2[2])), speed, paper_literal=paper_literal, tol=tol)
    return np.array(v)


def desired_modes(contacts: tuple[ContactGeometry, ...], v_t: Array | Vec3) -> tuple[str, ...]:
    """Each contact's mode under the desired motion: the sign of its sliding speed ``v_f . v_t``."""
    return desired_modes_scalars(tuple([g.scalars for g in contacts]), v_t)


def desired_modes_scalars(gs: tuple[ContactScalars, ...], v_t: Array | Vec3) -> tuple[str, ...]:
    """:func:`desired_modes` from the contacts' :class:`~synth.geometry.contact.ContactScalars` ``gs``."""
    t0, t1, t2 = (float(v_t[0]), float(v_t[1]), float(v_t[2])) if type(v_t) is not tuple else v_t
    scale = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    out = []
    for g in gs:
        f2 = g.vq / g.rho  # v_f = (n_y, -n_x, v_q / rho)
        out.append(mode_of_slip(g.ny * t0 - g.nx * t1 + f2 * t2, scale, math.sqrt(g.nx * g.nx + g.ny * g.ny + f2 * f2)))
    return tuple(out)


def mode_of_slip(slip: float, vt_norm: float, vf_norm: float) -> str:
    """``"stick"`` when the sliding speed ``slip = v_f . v_t`` is below ``STICK_REL_TOL |v_t| |v_f|``,
    else ``"slide+"`` or ``"slide-"`` by its sign."""
    if abs(slip) <= STICK_REL_TOL * vt_norm * vf_norm:
        return "stick"
    return "slide+" if slip > 0 else "slide-"


#: Sliding sense per mode name: +1 for ``slide+``, -1 for ``slide-``, 0 for ``stick``.
SLIDING_SENSE = {"slide+": 1, "slide-": -1, "stick": 0}


def sliding_sense(mode: str) -> int:
    """+1 for ``slide+``, -1 for ``slide-``, 0 for ``stick``."""
    return SLIDING_SENSE[mode]
