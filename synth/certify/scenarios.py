"""Scenarios of the uncertainty set: perturbed contact geometries.

A scenario assigns every contact a friction coefficient from the ``mu`` interval, a rotation
``theta`` of its normal (``|theta| <= normal_angle`` [rad]) and a displacement ``delta`` of its
contact point along the contact tangent ``t = (n_y, -n_x)`` (``|delta| <= position`` [length]).
The friction coefficient is common to all contacts (one interval for the problem); angle and
position errors are independent per contact.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from synth._types import Array
from synth.geometry.contact import ContactGeometry, ContactScalars
from synth.geometry.state import ContactState
from synth.model.problem import Uncertainty


@dataclass(frozen=True)
class Scenario:
    """One point of the uncertainty set: ``mu`` (None: each contact's nominal), and per contact
    ``theta`` [rad] and ``delta`` [length]."""

    mu: float | None
    theta: tuple[float, ...]
    delta: tuple[float, ...]

    @property
    def is_nominal(self) -> bool:
        """Whether nothing is perturbed."""
        return self.mu is None and not any(self.theta) and not any(self.delta)


def perturb_contact(g: ContactGeometry, theta: float, delta: float, mu: float | None) -> ContactGeometry:
    """The contact with its normal rotated by ``theta``, its point moved by ``delta`` along ``t``
    and friction ``mu`` (``None`` keeps it)."""
    if theta == 0.0 and delta == 0.0 and mu is None:
        return g
    k = g.scalars
    c, s = math.cos(theta), math.sin(theta)
    nx, ny = c * k.nx - s * k.ny, s * k.nx + c * k.ny
    cx, cy = k.cx + delta * k.ny, k.cy - delta * k.nx  # along the nominal tangent (n_y, -n_x)
    px, py = k.cx + k.rx, k.cy + k.ry  # the reference point, unchanged
    rx, ry = px - cx, py - cy
    m = k.mu if mu is None else float(mu)
    out = ContactGeometry(g.type, np.array((nx, ny)), math.atan2(ny, nx), g.D, g.gap, np.array((cx, cy)),
                          np.array((rx, ry)), g.edge_param, g.edge_length, g.rho, m)
    out.__dict__["scalars"] = ContactScalars(nx, ny, rx, ry, cx, cy, k.rho, m, nx * ry - ny * rx, nx * rx + ny * ry)
    return out


def perturb_state(state: ContactState, sc: Scenario) -> ContactState:
    """The contact state under scenario ``sc``."""
    gs = tuple(perturb_contact(g, sc.theta[k], sc.delta[k], sc.mu) for k, g in enumerate(state.contacts))
    out = ContactState(gs, state.damping, state.pose, state.rho)
    if "W" in state.__dict__:
        out.__dict__["W"] = state.W  # same damping
    return out


def vertex_scenarios(u: Uncertainty | None, n_contacts: int) -> list[Scenario]:
    """The nominal scenario followed by every vertex of the uncertainty box.

    With ``m`` uncertain parameters (the ``mu`` interval counts once, angle and position once per
    contact) there are ``1 + 2**m`` scenarios.
    """
    return list(_vertex_scenarios(u, n_contacts))


@functools.lru_cache(maxsize=64)
def _vertex_scenarios(u: Uncertainty | None, n_contacts: int) -> tuple[Scenario, ...]:
    return tuple(_vertices(u, n_contacts))


def _vertices(u: Uncertainty | None, n_contacts: int) -> list[Scenario]:
    nominal = Scenario(None, (0.0,) * n_contacts, (0.0,) * n_contacts)
    if u is None:
        return [nominal]
    mus: list[float | None] = list(u.mu) if u.mu is not None and u.mu[0] < u.mu[1] else [None]
    th = [-u.normal_angle, u.normal_angle] if u.normal_angle > 0 else [0.0]
    de = [-u.position, u.position] if u.position > 0 else [0.0]
    out = [nominal]
    for mu in mus:
        for thetas in itertools.product(th, repeat=n_contacts):
            for deltas in itertools.product(de, repeat=n_contacts):
                sc = Scenario(mu, tuple(thetas), tuple(deltas))
                if not sc.is_nominal:
                    out.append(sc)
    return out


def sample_scenarios(u: Uncertainty | None, n_contacts: int, n: int, rng: np.random.Generator) -> list[Scenario]:
    """``n`` scenarios drawn uniformly from the uncertainty box."""
    out = []
    for _ in range(n):
        mu = None if u is None or u.mu is None else float(rng.uniform(u.mu[0], u.mu[1]))
        a = 0.0 if u is None else u.normal_angle
        d = 0.0 if u is None else u.position
        out.append(Scenario(mu, tuple(float(x) for x in rng.uniform(-a, a, n_contacts)),
                            tuple(float(x) for x in rng.uniform(-d, d, n_contacts))))
    return out


def vertex_contacts(state: ContactState, u: Uncertainty | None) -> tuple[Array, Array, Array, Array, Array]:
    """The contacts in every scenario of :func:`vertex_scenarios` (``u``) at once: ``(n_x, n_y, r_x, r_y, mu)``,
    each of shape ``(K, S)``, the same floats as :func:`perturb_contact` gives scenario by scenario (an unperturbed
    contact keeps its own ``n`` and ``r``)."""
    K = len(state.contacts)
    de, c, s, none, muv, same = _vertex_arrays(u, K)
    k = np.array([(g.nx, g.ny, g.cx, g.cy, g.rx, g.ry, g.mu) for g in (geo.scalars for geo in state.contacts)])
    knx, kny, kcx, kcy, krx, kry, kmu = k.T[:, :, None]
    nx, ny = c * knx - s * kny, s * knx + c * kny
    cx, cy = kcx + de * kny, kcy - de * knx
    rx, ry = (kcx + krx) - cx, (kcy + kry) - cy
    mu = np.where(none, kmu, muv)
    if same.any():  # the contact itself (perturb_contact returns it unchanged)
        for kk, j in zip(*np.nonzero(same), strict=True):
            g = state.contacts[kk]
            nx[kk, j], ny[kk, j] = (float(x) for x in g.n)
            rx[kk, j], ry[kk, j] = (float(x) for x in g.r)
            mu[kk, j] = float(g.mu)
    return nx, ny, rx, ry, mu


@functools.lru_cache(maxsize=64)
def _vertex_arrays(u: Uncertainty | None, K: int) -> tuple[Array, ...]:
    """Per contact and vertex scenario ``delta``, ``cos theta``, ``sin theta`` (shape ``(K, S)``), whether ``mu`` is
    the nominal one and its value otherwise (``(1, S)``), whether nothing is perturbed (``(K, S)``); read-only."""
    scenarios = _vertex_scenarios(u, K)
    S = len(scenarios)
    th = np.array([sc.theta for sc in scenarios], dtype=float).T.reshape(K, S)
    de = np.array([sc.delta for sc in scenarios], dtype=float).T.reshape(K, S)
    c = np.empty((K, S))
    s = np.empty((K, S))
    for t in set(th.ravel().tolist()):  # math.cos / math.sin, as perturb_contact (numpy's may round differently)
        at = th == t
        c[at] = math.cos(t)
        s[at] = math.sin(t)
    none = np.array([[sc.mu is None for sc in scenarios]])
    muv = np.array([[0.0 if sc.mu is None else float(sc.mu) for sc in scenarios]])
    same = (th == 0.0) & (de == 0.0) & none
    out = (de, c, s, none, muv, same)
    for a in out:
        a.setflags(write=False)
    return out
