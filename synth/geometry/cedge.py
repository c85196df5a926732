"""Two basic contacts: the C-edge curve ``L_ij`` (eq. 4) and its tangent (Prop. 7).

The C-edge is the intersection of two C-faces. Its tangent at a configuration is
``n'_i x n'_j`` (both C-face gradients are orthogonal to it), with the sense whose dot product
with ``p2 - p1`` is positive (``conventions.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from synth._types import Array, Vec3
from synth.checks import check_instance, check_number, check_vector
from synth.errors import IllPosedError
from synth.geometry.contact import ContactGeometry, face_line
from synth.model.problem import ContactSpec, Problem, check_problem, check_spec


@dataclass(frozen=True)
class CEdgeSection:
    """The C-edge curve ``L_ij`` at one orientation ``phi``.

    ``kind`` is ``"point"`` (the generic case: ``point`` is ``(x, y, q)`` from eq. 4),
    ``"line"`` (parallel or antiparallel normals with coincident ruling lines: every point
    ``point + s * direction`` is on both C-faces) or ``"empty"`` (parallel, distinct lines).
    """

    kind: str
    point: Array | None
    direction: Array | None


def c_edge_section(problem: Problem, ci: ContactSpec, cj: ContactSpec, phi: float,
                   tol: float | None = None) -> CEdgeSection:
    """Section of ``L_ij`` at orientation ``phi`` (eq. 4, with the parallel case).

    For ``sin(psi_j - psi_i) != 0`` the ruling lines meet in one point
    ``x = (D_i sin psi_j - D_j sin psi_i) / sin(psi_j - psi_i)``,
    ``y = -(D_i cos psi_j - D_j cos psi_i) / sin(psi_j - psi_i)``, ``q = rho phi``.
    Otherwise they coincide when ``D_i = D_j`` (parallel normals) or ``D_i = -D_j`` (antiparallel).
    """
    check_problem(problem)
    check_spec(problem, ci, "ci")
    check_spec(problem, cj, "cj")
    check_number(phi, "phi")
    tol = problem.tol if tol is None else check_number(tol, "tol", 0.0)
    ni, Di = face_line(problem.mobile, problem.fixed[ci.fixed], ci.type, ci.mobile_index, ci.fixed_index, phi)
    nj, Dj = face_line(problem.mobile, problem.fixed[cj.fixed], cj.type, cj.mobile_index, cj.fixed_index, phi)
    psi_i, psi_j = math.atan2(ni[1], ni[0]), math.atan2(nj[1], nj[0])
    s = math.sin(psi_j - psi_i)
    q = problem.rho * phi
    if abs(s) > 1e-12:
        x = (Di * math.sin(psi_j) - Dj * math.sin(psi_i)) / s
        y = -(Di * math.cos(psi_j) - Dj * math.cos(psi_i)) / s
        return CEdgeSection("point", np.array([x, y, q]), None)
    same = float(ni @ nj) > 0
    if (same and abs(Di - Dj) <= tol) or (not same and abs(Di + Dj) <= tol):
        return CEdgeSection("line", np.array([Di * ni[0], Di * ni[1], q]), np.array([ni[1], -ni[0], 0.0]))
    return CEdgeSection("empty", None, None)


def c_edge_tangent(gi: ContactGeometry, gj: ContactGeometry, toward: Array, *,
                   rel_tol: float = 1e-9) -> Array:
    """Unit tangent of the C-edge, ``unit(n'_i x n'_j)``, oriented so that ``t . toward > 0``.

    Parameters
    ----------
    gi, gj : ContactGeometry
        The two contacts at the same configuration.
    toward : array (3,)
        Usually ``p2 - p1``.
    rel_tol : float
        Relative size of ``n'_i x n'_j`` below which the C-edge is degenerate.

    Raises
    ------
    IllPosedError
        If the C-face normals are parallel (degenerate C-edge) or ``toward`` is orthogonal to
        the tangent (the goal gives no sense of motion along the C-edge).
    """
    check_instance(gi, ContactGeometry, "gi")
    check_instance(gj, ContactGeometry, "gj")
    toward = check_vector(toward, "toward")
    check_number(rel_tol, "rel_tol", 0.0, 1.0)
    w = (float(toward[0]), float(toward[1]), float(toward[2]))
    return np.array(c_edge_direction(gi.scalars.n_prime, gj.scalars.n_prime, w, rel_tol=rel_tol))


def c_edge_direction(a: Vec3, b: Vec3, toward: Vec3, *, rel_tol: float = 1e-9) -> Vec3:
    """:func:`c_edge_tangent` on plain-float normals ``a = n'_i``, ``b = n'_j`` (the hot path: the arithmetic of
    :mod:`synth.geometry.vec3`'s ``cross``, ``norm``, ``dot`` and ``scale``, written out)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    t0, t1, t2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    nt = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if nt <= rel_tol * math.sqrt(a0 * a0 + a1 * a1 + a2 * a2) * math.sqrt(b0 * b0 + b1 * b1 + b2 * b2):
        raise IllPosedError(
            f"degenerate C-edge: the C-face normals n'_i = {[round(x, 6) for x in a]} and "
            f"n'_j = {[round(x, 6) for x in b]} are parallel, so the two contacts do not define a curve")
    w0, w1, w2 = toward
    d = (t0 * w0 + t1 * w1 + t2 * w2) / nt
    if abs(d) <= rel_tol * max(1.0, math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)):
        raise IllPosedError(
            "the goal direction p2 - p1 is orthogonal to the C-edge tangent: no sense of motion "
            "along the C-edge moves toward the goal")
    s = (1.0 if d > 0 else -1.0) / nt
    return (s * t0, s * t1, s * t2)
