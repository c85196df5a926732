"""Vectorized nominal one-contact commands for sweeps: ``synthesize_many``.

For one contact, no uncertainty and the default objective, the command QP of :mod:`synth.commands.qp.build`
has its optimum where both of its terms vanish: ``v_o = v_t`` and ``lam = lam*`` (the target force
on the desired cone edge ``d = n' - sigma mu v_f``, or ``n'`` when sticking). Its constraints
``lam >= 0``, ``n' . v_o = 0`` and ``sigma v_f . v_o >= 0`` hold there by construction, so that
point satisfies the KKT conditions with zero multipliers and is *the* solution of the strictly
convex QP:

    v_c = v_t - B^-1 d lam*,   lam* = push / (|d| |B^-1 d_hat|).

``synthesize_many`` evaluates it for N contacts at once with numpy (shapes ``(N, ...)``) and
agrees with :func:`synth.synthesize` to solver precision (tested to 1e-9). Rows where the command
is ill-posed (at the goal, no direction, ``n'^T B^-1 d <= 0``) come back as NaN and are flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synth._types import Array
from synth.geometry.desired import STICK_REL_TOL
from synth.geometry.state import ContactState


@dataclass(frozen=True)
class ContactArrays:
    """N one-contact situations as arrays: normals ``n`` (N, 2), lever arms ``r = p - c`` (N, 2),
    ``rho`` (N,), ``mu`` (N,), start ``p1`` (N, 3) in ``(x, y, q)``."""

    n: Array
    r: Array
    rho: Array
    mu: Array
    p1: Array

    @staticmethod
    def from_states(states: list[ContactState]) -> ContactArrays:
        """Stack one-contact states."""
        g = [s.contacts[0] for s in states]
        return ContactArrays(np.array([x.n for x in g]), np.array([x.r for x in g]),
                             np.array([x.rho for x in g], dtype=float), np.array([x.mu for x in g], dtype=float),
                             np.array([s.pose.generalized(s.rho) for s in states]))


def synthesize_many(ca: ContactArrays, p2: Array, *, speed: float | Array, push: float | Array,
                    damping: Array | None = None, tol: float = 1e-12) -> tuple[Array, Array]:
    """Nominal QP commands for N one-contact situations at once.

    Parameters
    ----------
    ca : ContactArrays
        The contacts and starts.
    p2 : array (N, 3) or (3,)
        Goals in ``(x, y, q)`` [length].
    speed, push : float or array (N,)
        ``|v_t|`` and ``|B^-1 g*|`` [length/s].
    damping : array (3, 3) or (N, 3, 3), optional
        ``B`` (default identity).
    tol : float
        Goal distance below which a row is ill-posed [length].

    Returns
    -------
    v_c : array (N, 3)
        Commands; NaN rows where ill-posed.
    ok : array (N,) of bool
        Rows that are well posed.
    """
    nx, ny = ca.n[:, 0], ca.n[:, 1]
    rx, ry = ca.r[:, 0], ca.r[:, 1]
    rho, mu = ca.rho, ca.mu
    nq = nx * ry - ny * rx
    vq = nx * rx + ny * ry
    npr = np.column_stack((nx, ny, nq / rho))
    vf = np.column_stack((ny, -nx, vq / rho))
    p1 = ca.p1
    d = np.broadcast_to(p2, p1.shape) - p1
    dist = np.linalg.norm(d, axis=1)
    alpha = d[:, 2] / rho
    ca_, sa = np.cos(alpha), np.sin(alpha)
    cx, cy = p1[:, 0] - rx, p1[:, 1] - ry
    ax = cx + ca_ * rx - sa * ry
    ay = cy + sa * rx + ca_ * ry
    p2b = np.broadcast_to(p2, p1.shape)
    alpha_s = (p2b[:, 0] - ax) * ny - (p2b[:, 1] - ay) * nx
    w = np.column_stack((-alpha * ry + alpha_s * ny, alpha * rx - alpha_s * nx, alpha * rho))
    nw = np.linalg.norm(w, axis=1)
    v_t = (np.asarray(speed, dtype=float) / np.where(nw > 0, nw, 1.0))[:, None] * w
    s = np.einsum("ij,ij->i", vf, v_t)
    thresh = STICK_REL_TOL * np.linalg.norm(v_t, axis=1) * np.linalg.norm(vf, axis=1)
    sigma = np.where(np.abs(s) <= thresh, 0.0, np.sign(s))
    dd = npr - (sigma * mu)[:, None] * vf
    dhat = dd / np.linalg.norm(dd, axis=1)[:, None]
    if damping is None:
        Wd = dhat
        nWd = np.einsum("ij,ij->i", npr, dd)
    else:
        W = np.linalg.inv(damping)
        Wd = np.einsum("jk,ik->ij", W, dhat) if W.ndim == 2 else np.einsum("ijk,ik->ij", W, dhat)
        nWd = np.einsum("ij,ij->i", npr, Wd)
    scale = np.asarray(push, dtype=float) / np.linalg.norm(Wd, axis=1)
    v_c = v_t - scale[:, None] * Wd
    ok = (dist > tol) & (nw > tol) & (nWd > 0)
    v_c[~ok] = np.nan
    return v_c, ok
