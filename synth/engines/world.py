"""The engine-neutral description of a problem's world: convex pieces, friction per piece pair, joint damping.

Both engines build their models from a :class:`World`:

- every polygon is cut into convex pieces (:func:`synth.engines.convex.convex_pieces`), the mobile ones in
  {T}, the fixed ones in {W};
- friction is set per pair (mobile piece, fixed piece): a listed contact's ``mu`` on the pairs that hold its
  features (type B: the mobile pieces with the vertex, the fixed piece with the edge; type A: the mobile
  piece with the edge, the fixed pieces with the vertex), the problem's default ``mu`` on all others. Two
  listed contacts with different ``mu`` on one pair cannot be represented: :class:`EngineError`;
- the damping controller ``f = B (v_c - v)`` in generalized coordinates ``v = (v_x, v_y, rho omega)`` acts in the
  joint coordinates ``theta = (x, y, phi)`` as ``tau = S B S (theta_dot_c - theta_dot)`` with
  ``S = diag(1, 1, rho)``: ``v = S theta_dot`` and the power ``f . v = (S f) . theta_dot`` is the same in both,
  so the joint forces are ``tau = S f``. ``K = S B S`` is symmetric positive definite; its eigen-decomposition
  ``K = sum_j lambda_j e_j e_j^T`` gives three decoupled dampers along ``e_j`` (MuJoCo: fixed tendons with
  velocity actuators).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from synth.engines import EngineError
from synth.engines.convex import convex_pieces, piece_of_edge, pieces_of_vertex
from synth.engines.settings import EngineSettings, derive_settings, time_scale
from synth.model.kinds import kind
from synth.model.problem import ContactSpec, Problem

Array = NDArray[np.float64]


@dataclass(frozen=True)
class World:
    """What an engine model needs (see the module docstring).

    Attributes
    ----------
    mobile_pieces : tuple of array (k, 2)
        Convex pieces of the mobile polygon, counter-clockwise, in {T} [length].
    fixed_pieces : tuple of (int, array (k, 2))
        Convex pieces of the fixed polygons: the polygon's index and the vertices in {W} [length].
    friction : dict (int, int) -> float
        ``mu`` per (mobile piece, fixed piece) pair, every pair listed.
    joint_damping : array (3, 3)
        ``K = S B S`` in joint coordinates ``(x, y, phi)``.
    damper_gains, damper_axes : array (3,), array (3, 3)
        Eigenvalues ``lambda_j`` and unit eigenvectors ``e_j`` (rows) of ``K``.
    rho : float
        Radius of gyration [length].
    settings : EngineSettings
    mobile_polygon : array (n, 2)
        The mobile polygon in {T}.
    fixed_polygons : tuple of array (k, 2)
        The fixed polygons in {W}.
    contacts : tuple of ContactSpec
        The contacts whose friction is set (:attr:`friction`).
    mu : float
        The default friction coefficient.
    """

    mobile_pieces: tuple[Array, ...]
    fixed_pieces: tuple[tuple[int, Array], ...]
    friction: dict[tuple[int, int], float]
    joint_damping: Array
    damper_gains: Array
    damper_axes: Array
    rho: float
    settings: EngineSettings
    mobile_polygon: Array
    fixed_polygons: tuple[Array, ...]
    contacts: tuple[ContactSpec, ...]
    mu: float

    def joint_velocity(self, v: Array) -> Array:
        """Generalized ``(v_x, v_y, v_q)`` -> joint ``(v_x, v_y, omega)``: ``S^-1 v``."""
        return np.array([v[0], v[1], v[2] / self.rho])

    def generalized_velocity(self, w: Array) -> Array:
        """Joint ``(v_x, v_y, omega)`` -> generalized ``(v_x, v_y, v_q = rho omega)``: ``S w``."""
        return np.array([w[0], w[1], self.rho * w[2]])


def problem_settings(problem: Problem) -> EngineSettings:
    """The settings of :mod:`synth.engines.settings` for a problem's motion from its start to its goal."""
    dist = float(np.linalg.norm(problem.p2 - problem.p1))
    c = problem.command
    return derive_settings(problem.damping, problem.size, time_scale(dist, c.speed, c.push, problem.size))


def joint_damping(B: Array, rho: float) -> Array:
    """``K = S B S``, ``S = diag(1, 1, rho)``: the damping ``B`` (generalized coordinates) in joint coordinates."""
    S = np.diag([1.0, 1.0, rho])
    return np.asarray(S @ np.asarray(B, dtype=float) @ S, dtype=float)


def _friction(problem: Problem, contacts: Sequence[ContactSpec], mobile: list[list[int]],
              fixed: list[list[list[int]]], offsets: list[int]) -> dict[tuple[int, int], float]:
    """``mu`` per (mobile piece, global fixed piece) pair (see the module docstring)."""
    nm = problem.mobile.n
    listed: dict[tuple[int, int], tuple[float, ContactSpec]] = {}
    for c in contacts:
        fpieces = fixed[c.fixed]
        nf = problem.fixed[c.fixed].n
        if kind(c.type).mobile_feature == "vertex":  # type B
            ms = pieces_of_vertex(mobile, c.mobile_index)
            fs = [piece_of_edge(fpieces, c.fixed_index, nf)]
        else:
            ms = [piece_of_edge(mobile, c.mobile_index, nm)]
            fs = pieces_of_vertex(fpieces, c.fixed_index)
        for i in ms:
            for j in fs:
                key = (i, offsets[c.fixed] + j)
                if key in listed and listed[key][0] != c.mu:
                    other = listed[key][1]
                    raise EngineError(f"{problem.path}: contacts {other.describe()} (mu {other.mu}) and "
                                      f"{c.describe()} (mu {c.mu}) fall on the same pair of convex pieces, "
                                      "which an engine gives one friction coefficient; give them the same mu")
                listed[key] = (c.mu, c)
    n_fixed = offsets[-1]
    return {(i, j): listed[(i, j)][0] if (i, j) in listed else problem.mu
            for i in range(len(mobile)) for j in range(n_fixed)}


def world_of(problem: Problem, settings: EngineSettings | None = None,
             contacts: Sequence[ContactSpec] | None = None) -> World:
    """The :class:`World` of ``problem``; ``contacts`` (default: the problem's) set the friction of their pairs,
    ``settings`` default to :func:`problem_settings`."""
    settings = problem_settings(problem) if settings is None else settings
    mobile = convex_pieces(problem.mobile.vertices)
    fixed = [convex_pieces(f.vertices) for f in problem.fixed]
    offsets = [0]
    for f in fixed:
        offsets.append(offsets[-1] + len(f))
    specs = tuple(problem.contacts if contacts is None else contacts)
    friction = _friction(problem, specs, mobile, fixed, offsets)
    K = joint_damping(problem.damping, problem.rho)
    lam, vec = np.linalg.eigh(K)
    mv = problem.mobile.vertices
    return World(mobile_pieces=tuple(np.array(mv[p]) for p in mobile),
                 fixed_pieces=tuple((k, np.array(problem.fixed[k].vertices[p])) for k, f in enumerate(fixed)
                                    for p in f),
                 friction=friction, joint_damping=K, damper_gains=np.asarray(lam, dtype=float),
                 damper_axes=np.asarray(vec.T, dtype=float), rho=problem.rho, settings=settings,
                 mobile_polygon=np.array(mv), fixed_polygons=tuple(np.array(f.vertices) for f in problem.fixed),
                 contacts=specs, mu=problem.mu)
