"""The C-face of one basic contact as a surface in ``(x, y, q)``: its ruling segments (Prop. 1), the orientations
where it exists (Def. 3), and the contact geometry at any point of it (for pictures and tests)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from synth._types import Array
from synth.geometry.contact import ContactGeometry, basic_contact
from synth.model.problem import ContactSpec, Pose, Problem


def ruling_segment(problem: Problem, spec: ContactSpec, phi: float,
                   edge_range: tuple[float, float] = (0.0, 1.0)) -> Array:
    """End points of the ruling segment of the C-face of ``spec`` at orientation ``phi``.

    The segment is the set of reference-point positions at orientation ``phi`` for which the
    contact holds with the contact point inside its contact edge (Prop. 1): for type B (mobile
    vertex ``v`` against the fixed edge ``a -> b``) ``(x, y) = a + s (b - a) - R(phi) v``; for type
    A (mobile edge ``u0 -> u1`` against the fixed vertex ``m``) ``(x, y) = m - R(phi) (u0 + s (u1 - u0))``,
    with the edge parameter ``s`` running over ``edge_range`` (``(0, 1)``: the whole edge).

    Returns
    -------
    array (2, 3)
        The points ``(x, y, rho phi)`` at ``s = edge_range[0]`` and ``s = edge_range[1]``.
    """
    out = []
    for s in edge_range:
        xy = spec.kind.ruling_point(problem.mobile, problem.fixed[spec.fixed], spec.mobile_index, spec.fixed_index,
                                    phi, s)
        out.append([float(xy[0]), float(xy[1]), problem.rho * phi])
    return np.array(out)


def _wrap_near(a: float, ref: float) -> float:
    return ref + (a - ref + math.pi) % (2 * math.pi) - math.pi


def valid_phi_interval(problem: Problem, spec: ContactSpec, phi0: float | None = None) -> tuple[float, float]:
    """The orientations around ``phi0`` (default: the start) where the basic contact exists (Def. 3).

    The C-face only exists where the edges adjacent to the contact vertex do not enter the other
    object. Type B: both mobile edges leaving the vertex, rotated into {W}, must point to the free
    side of the fixed edge (``n . R(phi) d >= 0``). Type A: both fixed edges leaving the fixed
    vertex must stay out of the mobile object (``n(phi) . d <= 0``). Each condition is
    ``cos(phi - c_k) >= 0``, a half circle of orientations; the result is their intersection.

    Returns
    -------
    (float, float)
        ``(phi_min, phi_max)`` [rad], with ``phi_min <= phi0 <= phi_max``.

    Raises
    ------
    ValueError
        If the contact does not exist at ``phi0``.
    """
    phi0 = problem.start.phi if phi0 is None else phi0
    centers = spec.kind.adjacency_centers(problem.mobile, problem.fixed[spec.fixed], spec.mobile_index,
                                          spec.fixed_index)
    lo, hi = -math.inf, math.inf
    for c in centers:
        c = _wrap_near(c, phi0)
        if abs(phi0 - c) > math.pi / 2 + 1e-12:
            raise ValueError(f"{spec.describe()} does not exist at phi = {phi0:g}: an adjacent edge enters "
                             "the other object")
        lo, hi = max(lo, c - math.pi / 2), min(hi, c + math.pi / 2)
    return lo, hi


def contact_at(problem: Problem, spec: ContactSpec, p: ArrayLike) -> ContactGeometry:
    """The contact geometry of ``spec`` at the generalized point ``p = (x, y, q)``."""
    x, y, q = (float(t) for t in np.asarray(p, dtype=float))
    return basic_contact(problem.mobile, problem.fixed[spec.fixed], spec.type, spec.mobile_index,
                         spec.fixed_index, Pose(x, y, q / problem.rho), problem.rho, spec.mu)
