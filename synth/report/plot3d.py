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
from synth.geometry.cface import contact_at, ruling_segment, valid_phi_interval
from synth.geometry.contact import ContactGeometry
from synth.model.problem import ContactSpec, Problem


def _rot(phi: float) -> Array:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _unit(v: Array) -> Array:
    return v / float(np.linalg.norm(v))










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
