"""Detection of the basic contacts active at a configuration.

A vertex-edge pair is a basic contact when the vertex lies on the edge's line within ``tol``
(``|gap| <= tol``), its projection lies inside the edge segment, and the edges adjacent to the
vertex do not enter the other object (the pair is inside the C-face's domain, Def. 3).
"""

from __future__ import annotations

import numpy as np

from .contact import basic_contact
from .polygon import Polygon
from .problem import ContactSpec, Pose


def _adjacent_ok(n: np.ndarray, apex: np.ndarray, prev: np.ndarray, nxt: np.ndarray, side: float,
                 tol: float) -> bool:
    for w in (prev, nxt):
        d = w - apex
        if side * float(n @ d) < -tol * max(1.0, float(np.linalg.norm(d))):
            return False
    return True


def detect_contacts(mobile: Polygon, fixed: tuple[Polygon, ...], pose: Pose, tol: float, mu: float,
                    rho: float = 1.0) -> list[ContactSpec]:
    """Basic contacts active at ``pose``, type B first, each sorted by feature index.

    Parameters
    ----------
    mobile : Polygon
        Mobile polygon in {T}.
    fixed : tuple of Polygon
        Fixed polygons in {W}.
    pose : Pose
        Configuration of {T}.
    tol : float
        Gap and edge tolerance [length].
    mu : float
        Friction coefficient given to the detected contacts.
    rho : float
        Radius of gyration [length] (used only to build the geometry).
    """
    found: list[ContactSpec] = []
    wv = mobile.transformed(pose.x, pose.y, pose.phi)
    nm = mobile.n
    for f, poly in enumerate(fixed):
        for e in range(poly.n):
            for v in range(nm):
                g = basic_contact(mobile, poly, "B", v, e, pose, rho, mu)
                if abs(g.gap) <= tol and g.inside_edge(tol) and _adjacent_ok(
                        g.n, wv[v], wv[v - 1], wv[(v + 1) % nm], +1.0, tol):
                    found.append(ContactSpec("B", v, f, e, mu))
    for f, poly in enumerate(fixed):
        fv = poly.vertices
        for m in range(poly.n):
            for e in range(nm):
                g = basic_contact(mobile, poly, "A", e, m, pose, rho, mu)
                if abs(g.gap) <= tol and g.inside_edge(tol) and _adjacent_ok(
                        g.n, fv[m], fv[m - 1], fv[(m + 1) % poly.n], -1.0, tol):
                    found.append(ContactSpec("A", e, f, m, mu))
    return found
