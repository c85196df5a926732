"""Hypothesis strategies for random contact problems, and first-principles geometry for the tests.

Everything here is computed from the raw polygons and the rigid motion ``w = (x, y) + R(phi) v``
(never from the formulas of ``synth.geometry.contact``), so the tests compare the library with an
independent computation.

Random problems are built through :func:`synth.make_problem` from random convex polygons placed
so that each listed contact holds at the start without overlap: for a type-B contact the fixed
edge's line is a supporting line of the mobile polygon at the contact vertex (its normal is
drawn inside the vertex's normal cone), for a type-A contact the mobile edge's line supports the
fixed polygon at the contact vertex. Convex polygons on the two sides of a line only touch.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from numpy.typing import NDArray

from synth import ContactSpec, Problem, make_problem
from synth.model.overlap import penetration

Array = NDArray[np.float64]

#: Settings shared by the property tests: 50 examples, no deadline, derandomized (fixed seed).
SETTINGS: dict[str, Any] = {"max_examples": 50, "deadline": None, "derandomize": True, "database": None}


def rot(phi: float) -> Array:
    """Rotation matrix ``R(phi)``, shape (2, 2)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def cross2(a: Array, b: Array) -> float:
    """z-component of the cross product of two plane vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


def unit(v: Array) -> Array:
    """``v / |v|``."""
    return v / float(np.linalg.norm(v))


def move(v: Array, x: float, y: float, phi: float) -> Array:
    """Point ``v`` of {T} seen in {W} at pose ``(x, y, phi)``."""
    return np.array([x, y]) + rot(phi) @ np.asarray(v, dtype=float)


def angle_of(v: Array) -> float:
    """Polar angle of a plane vector [rad]."""
    return math.atan2(float(v[1]), float(v[0]))


def outward(a: Array, b: Array) -> Array:
    """Outward unit normal of the edge ``a -> b`` of a counter-clockwise polygon."""
    d = b - a
    return np.array([d[1], -d[0]]) / float(np.linalg.norm(d))


def pose_of(p: Array, rho: float) -> tuple[float, float, float]:
    """``(x, y, phi)`` of generalized coordinates ``p = (x, y, q)``."""
    return float(p[0]), float(p[1]), float(p[2]) / rho


def exact_gap(problem: Problem, spec: ContactSpec, p: Array) -> float:
    """Signed distance (positive when separated) of the contact vertex from the contact edge's line.

    Type B: the mobile vertex, moved rigidly to ``p``, from the fixed edge's line.
    Type A: the fixed vertex from the line of the mobile edge moved rigidly to ``p``; positive on
    the outer side of the mobile edge. Both use ``-cross(d, w - a) / |d|`` for the edge ``a -> b``
    with ``d = b - a`` (CCW polygons have their interior on the left of every edge).
    """
    x, y, phi = pose_of(p, problem.rho)
    mob = problem.mobile.vertices
    fix = problem.fixed[spec.fixed].vertices
    if spec.type == "B":
        w = move(mob[spec.mobile_index], x, y, phi)
        a, b = fix[spec.fixed_index], fix[(spec.fixed_index + 1) % len(fix)]
    else:
        w = fix[spec.fixed_index]
        a = move(mob[spec.mobile_index], x, y, phi)
        b = move(mob[(spec.mobile_index + 1) % len(mob)], x, y, phi)
    d = b - a
    return -cross2(d, w - a) / float(np.linalg.norm(d))


def material_point(problem: Problem, c: Array, p0: Array) -> Callable[[Array], Array]:
    """World position, as a function of ``p``, of the mobile object's material point at ``c`` at ``p0``."""
    x0, y0, phi0 = pose_of(p0, problem.rho)
    u = rot(phi0).T @ (np.asarray(c, dtype=float) - np.array([x0, y0]))

    def at(p: Array) -> Array:
        return move(u, *pose_of(p, problem.rho))

    return at


def fd_gradient(f: Callable[[Array], float], p: Array, h: float = 1e-6) -> Array:
    """Central finite-difference gradient of a scalar function of ``p`` (shape (3,))."""
    out = np.zeros(3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        out[k] = (f(p + e) - f(p - e)) / (2 * h)
    return out


def fd_velocity(f: Callable[[Array], Array], p: Array, v: Array, h: float = 1e-6) -> Array:
    """Central finite difference ``(f(p + h v) - f(p - h v)) / 2h``."""
    return (f(p + h * v) - f(p - h * v)) / (2 * h)


def solve_xy(problem: Problem, si: ContactSpec, sj: ContactSpec, q: float, guess: Array) -> Array:
    """Point ``(x, y, q)`` of the C-edge ``g_i = g_j = 0`` at ``q``, by Newton on the exact gaps.

    The Jacobian is a finite difference of the exact gaps; the answer is set by the residual,
    which is driven to rounding level.
    """
    xy = np.array(guess[:2], dtype=float)

    def F(z: Array) -> Array:
        p = np.array([z[0], z[1], q])
        return np.array([exact_gap(problem, si, p), exact_gap(problem, sj, p)])

    for _ in range(30):
        r = F(xy)
        if float(np.max(np.abs(r))) < 1e-15:
            break
        h = 1e-7
        J = np.column_stack([(F(xy + h * e) - F(xy - h * e)) / (2 * h) for e in np.eye(2)])
        xy = xy - np.linalg.solve(J, r)
    return np.array([xy[0], xy[1], q])


def convex_vertices(draw: st.DrawFn, n_min: int = 3, n_max: int = 7, size: float = 1.0) -> Array:
    """A random counter-clockwise convex polygon: points on a rotated ellipse, in angular order."""
    n = draw(st.integers(n_min, n_max))
    gaps = np.array([draw(st.floats(0.25, 1.0)) for _ in range(n)])
    theta = draw(st.floats(0, 2 * math.pi)) + 2 * math.pi * np.cumsum(gaps) / gaps.sum()
    ax, ay = draw(st.floats(0.4, 1.0)) * size, draw(st.floats(0.4, 1.0)) * size
    tilt = draw(st.floats(-math.pi, math.pi))
    center = np.array([draw(st.floats(-0.6, 0.6)), draw(st.floats(-0.6, 0.6))]) * size
    pts = np.column_stack((ax * np.cos(theta), ay * np.sin(theta)))
    return center + pts @ rot(tilt).T


def cone_direction(poly: Array, k: int, lam: float) -> Array:
    """Unit direction inside the normal cone of vertex ``k`` of a CCW convex polygon.

    ``lam = 0`` gives the outward normal of edge ``k - 1``, ``lam = 1`` that of edge ``k``.
    """
    n = len(poly)
    n_prev = outward(poly[k - 1], poly[k])
    n_next = outward(poly[k], poly[(k + 1) % n])
    ext = math.atan2(cross2(n_prev, n_next), float(n_prev @ n_next))
    return rot(lam * ext) @ n_prev


def place(poly: Array, anchor: Array, target: Array, direction: Array, target_direction: Array) -> Array:
    """Rigidly move ``poly`` so that ``anchor -> target`` and ``direction -> target_direction``."""
    R = rot(angle_of(target_direction) - angle_of(direction))
    return target + (poly - anchor) @ R.T


@dataclass(frozen=True)
class Scenario:
    """A random problem whose listed contacts hold at the start ``p1``."""

    problem: Problem
    specs: tuple[ContactSpec, ...]

    @property
    def p(self) -> Array:
        """The start in generalized coordinates."""
        return self.problem.p1

    @property
    def pair(self) -> tuple[ContactSpec, ContactSpec]:
        """The two contacts of a two-contact scenario."""
        i, j = self.specs
        return i, j


@st.composite
def scenarios(draw: st.DrawFn, kinds: Sequence[str] | None = None, n_contacts: int = 1,
              rho: float | None = None, mu: float | None = None) -> Scenario:
    """Random problem with ``n_contacts`` basic contacts holding at the start.

    ``kinds`` fixes the contact types (default: drawn). Each contact has its own fixed convex
    polygon. ``rho`` and ``mu`` are drawn unless given (``rho`` may also be defaulted).
    """
    mobile = convex_vertices(draw)
    x, y, phi = draw(st.floats(-2, 2)), draw(st.floats(-2, 2)), draw(st.floats(-math.pi, math.pi))
    world = mobile @ rot(phi).T + np.array([x, y])
    nm = len(mobile)
    types = list(kinds) if kinds is not None else [draw(st.sampled_from("AB")) for _ in range(n_contacts)]
    fixed: list[list[list[float]]] = []
    contacts: list[dict[str, Any]] = []
    for i, kind in enumerate(types):
        poly = convex_vertices(draw, size=draw(st.floats(0.5, 2.0)))
        lam, s = draw(st.floats(0.15, 0.85)), draw(st.floats(0.15, 0.85))
        if kind == "B":
            k = draw(st.integers(0, nm - 1))
            e = draw(st.integers(0, len(poly) - 1))
            u = cone_direction(world, k, lam)  # outward from the mobile polygon at the contact vertex
            a, b = poly[e], poly[(e + 1) % len(poly)]
            placed = place(poly, a + s * (b - a), world[k], outward(a, b), -u)
            contacts.append({"type": "B", "mobile_vertex": k, "fixed": i, "fixed_edge": e})
        else:
            k = draw(st.integers(0, nm - 1))
            m = draw(st.integers(0, len(poly) - 1))
            a, b = world[k], world[(k + 1) % nm]
            c = a + s * (b - a)
            placed = place(poly, poly[m], c, cone_direction(poly, m, lam), -outward(a, b))
            contacts.append({"type": "A", "mobile_edge": k, "fixed": i, "fixed_vertex": m})
        fixed.append(placed.tolist())
    gx, gy, gphi = draw(st.floats(0.2, 1.0)), draw(st.floats(-1, 1)), draw(st.floats(-0.5, 0.5))
    # the goal must not overlap a fixed polygon (make_problem checks it): try the drawn offset, then its mirror
    for sgn in (1.0, -1.0):
        goal_world = mobile @ rot(phi + sgn * gphi).T + np.array([x + sgn * gx, y + sgn * gy])
        if all(penetration(goal_world, np.array(f), 1e-6 * 2.0) is None for f in fixed):
            break
    else:
        assume(False)
    data: dict[str, Any] = {
        "mu": draw(st.floats(0.0, 1.2)) if mu is None else mu,
        "mobile": {"vertices": mobile.tolist()},
        "fixed": [{"vertices": f} for f in fixed],
        "start": {"x": x, "y": y, "phi": phi},
        "goal": {"x": x + sgn * gx, "y": y + sgn * gy, "phi": phi + sgn * gphi},
        "contacts": contacts,
    }
    r = draw(st.one_of(st.none(), st.floats(0.3, 3.0))) if rho is None else rho
    if r is not None:
        data["rho"] = r
    problem = make_problem(data)
    return Scenario(problem, problem.contacts)


def box_problem(fixed: list[list[list[float]]], contacts: list[dict[str, Any]], start: tuple[float, float, float],
                goal: tuple[float, float, float], w: float = 1.0, h: float = 0.5, mu: float = 0.3,
                rho: float | None = None) -> Problem:
    """A ``w x h`` box centred on the origin of {T}, with the given fixed polygons and contacts."""
    data: dict[str, Any] = {
        "mu": mu,
        "mobile": {"vertices": [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]},
        "fixed": [{"vertices": f} for f in fixed],
        "start": dict(zip("x y phi".split(), start, strict=True)),
        "goal": dict(zip("x y phi".split(), goal, strict=True)),
        "contacts": contacts,
    }
    if rho is not None:
        data["rho"] = rho
    return make_problem(data)
