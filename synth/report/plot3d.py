"""Pictures in configuration space ``(x, y, q)``: C-faces, contact frames and friction cones.

Drawing helpers for the notebooks (matplotlib 3-D, ``mpl_toolkits.mplot3d``), after figures 1, 2,
5 and 6 of the paper. The geometric helpers (:func:`ruling_segment`, :func:`valid_phi_interval`)
only use :mod:`synth.geometry.contact`; the ``draw_*`` functions take an existing 3-D axes.

Imported lazily: ``import synth`` does not import this module nor matplotlib. All generalized
points and vectors are shape ``(3,)`` in ``(x, y, q = rho phi)`` [length]; angles in radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from synth._types import Array
from synth.geometry.contact import ContactGeometry, basic_contact
from synth.model.problem import ContactSpec, Pose, Problem


def _rot(phi: float) -> Array:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _unit(v: Array) -> Array:
    return v / float(np.linalg.norm(v))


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


def draw_c_face(ax: Any, problem: Problem, spec: ContactSpec, phis: Sequence[float], *,
                edge_range: tuple[float, float] = (0.0, 1.0), color: str = "#4c72b0", lw: float = 0.8,
                helices: bool = True, surface: bool = True) -> Array:
    """Draw the C-face of ``spec`` as its ruling segments at the orientations ``phis``.

    With ``helices`` the two curves through the segments' end points (helices, Prop. 1) are
    drawn too, and with ``surface`` a translucent ruled surface between consecutive segments.

    Returns
    -------
    array (len(phis), 2, 3)
        The segments' end points.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    segs = np.array([ruling_segment(problem, spec, float(phi), edge_range) for phi in phis])
    for s in segs:
        ax.plot(s[:, 0], s[:, 1], s[:, 2], color=color, lw=lw)
    if helices:
        for end in (0, 1):
            ax.plot(segs[:, end, 0], segs[:, end, 1], segs[:, end, 2], color="k", lw=1.0)
    if surface and len(segs) > 1:
        quads = [[segs[i, 0], segs[i, 1], segs[i + 1, 1], segs[i + 1, 0]] for i in range(len(segs) - 1)]
        ax.add_collection3d(Poly3DCollection(quads, facecolor=color, alpha=0.12, edgecolor="none"))
    return segs


def draw_vector(ax: Any, origin: ArrayLike, vec: ArrayLike, *, color: str = "k", label: str | None = None,
                lw: float = 1.6, ls: str = "-", arrow: float = 0.12) -> None:
    """Draw the arrow ``origin -> origin + vec`` in 3-D, labelled at its tip."""
    o = np.asarray(origin, dtype=float)
    v = np.asarray(vec, dtype=float)
    ax.quiver(*o, *v, color=color, lw=lw, linestyle=ls, arrow_length_ratio=arrow)
    if label:
        ax.text(*(o + 1.08 * v), label, color=color, fontsize=9)


def draw_tangent_plane(ax: Any, g: ContactGeometry, origin: ArrayLike, size: float, *,
                       color: str = "#55a868") -> None:
    """Draw the tangent plane ``Pi_t`` (orthogonal to ``n'``) as a square of side ``2 size`` at ``origin``."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    o = np.asarray(origin, dtype=float)
    a, b = _unit(g.t_r), g.t_p
    sq = [o + size * (i * a + j * b) for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    ax.add_collection3d(Poly3DCollection([sq], facecolor=color, alpha=0.18, edgecolor=color, lw=0.5))


def draw_contact_frame(ax: Any, g: ContactGeometry, origin: ArrayLike, length: float, *,
                       plane: bool = True) -> None:
    """Draw ``[t_r, t_p, n_hat]`` and ``[t_q, t_s]`` (unit vectors, eqs. 6-8) at ``origin``, with ``Pi_t``."""
    if plane:
        draw_tangent_plane(ax, g, origin, 0.8 * length)
    draw_vector(ax, origin, length * _unit(g.t_r), color="#c44e52", label="t_r")
    draw_vector(ax, origin, length * g.t_p, color="#dd8452", label="t_p")
    draw_vector(ax, origin, length * g.n_hat, color="k", label="n")
    draw_vector(ax, origin, length * g.t_s, color="#8172b3", label="t_s", ls="--")
    draw_vector(ax, origin, length * g.t_q, color="#937860", label="t_q", ls="--")


def cone_fan(g: ContactGeometry, *, mu: float | None = None, normalized_normal: bool = False,
             n: int = 24) -> Array:
    """Unit directions filling the generalized friction cone, from ``e_minus`` to ``e_plus``.

    The cone is planar (it lies in the friction plane ``Pi_f`` spanned by ``n'`` and ``v_f``,
    normal to ``t_r``); the directions are normalized convex combinations of its two edges.

    Returns
    -------
    array (n, 3)
    """
    em = g.cone_edge(-1, mu=mu, normalized_normal=normalized_normal)
    ep = g.cone_edge(+1, mu=mu, normalized_normal=normalized_normal)
    w = np.linspace(0.0, 1.0, n)[:, None]
    d = (1 - w) * em + w * ep
    return np.asarray(d / np.linalg.norm(d, axis=1, keepdims=True), dtype=float)


def draw_friction_cone(ax: Any, g: ContactGeometry, origin: ArrayLike, length: float, *,
                       mu: float | None = None, normalized_normal: bool = False, color: str = "#ccb974",
                       labels: bool = True) -> None:
    """Draw the generalized friction cone at ``origin``: a 2-D fan between ``e_minus`` and ``e_plus``."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    o = np.asarray(origin, dtype=float)
    fan = cone_fan(g, mu=mu, normalized_normal=normalized_normal)
    tris = [[o, o + length * fan[i], o + length * fan[i + 1]] for i in range(len(fan) - 1)]
    ax.add_collection3d(Poly3DCollection(tris, facecolor=color, alpha=0.45, edgecolor="none"))
    draw_vector(ax, o, length * fan[-1], color="#8c6d31", label="e+" if labels else None, lw=1.2)
    draw_vector(ax, o, length * fan[0], color="#8c6d31", label="e-" if labels else None, lw=1.2)


def set_equal_3d(ax: Any, points: ArrayLike, pad: float = 0.05, *, stretch_q: float = 1.0) -> None:
    """Equal scales on the three axes (the kinetic-energy metric of ``(x, y, q)``), fitting ``points``.

    ``stretch_q > 1`` draws the ``q`` axis that many times longer (angles are then distorted).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = hi - lo
    lo, hi = lo - pad * span.max(), hi + pad * span.max()
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(float(x) for x in (hi - lo) * np.array([1.0, 1.0, stretch_q])))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("q = rho phi")


__all__ = ["cone_fan", "contact_at", "draw_c_face", "draw_contact_frame", "draw_friction_cone",
           "draw_tangent_plane", "draw_vector", "ruling_segment", "set_equal_3d", "valid_phi_interval"]
