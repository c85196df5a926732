"""Perturbed worlds ("plants") for Monte Carlo runs: the true geometry and friction differ from the model.

The uncertainty set of a problem (``[uncertainty]``, ``docs/problem-format.md``) bounds, for every
contact, the rotation of its normal, the displacement of its contact point along its contact edge
and the friction coefficient. A plant realizes one point of that set as a *physically consistent
world*: rigid motions of the bodies, never independent per-contact edits, so that contacts sharing a
body stay consistent with each other. Full description: ``docs/sweep.md``.

- Friction: one coefficient ``mu`` for every contact (as :mod:`synth.certify.scenarios` does).
- Each fixed polygon ``f`` is rotated by ``theta_f`` about its pivot and shifted by ``delta_f``
  along its tangent. This rotates the normal of every type-B contact on ``f`` (the normal is the
  fixed edge's) and moves the contact point of every type-A contact on ``f`` (the fixed vertex)
  along the mobile edge.
- The mobile polygon is moved rigidly in its own frame {T} (a grasp error) by ``alpha`` about its
  pivot and ``sigma`` along its tangent: this rotates the normal of every type-A contact (the
  normal is the mobile edge's) and moves the contact point of every type-B contact (the mobile
  vertex) relative to the reference point, i.e. changes its lever arm.
- The start pose is offset by a start-pose error and then re-projected (Newton on the exact gaps
  of the plant, ``n'`` as the Jacobian, minimum-norm steps) so that the listed contacts hold
  exactly in the plant; samples whose projected start overlaps a body or puts a contact point
  outside its edge are redrawn.

Pivots and tangents come from *reference contacts*: for a problem, its contacts at the start; for
a task, the declared contacts of every contact step at that step's goal. A body's pivot is the mean
of the contact points on it (so two contacts on the same fixed polygon, or on the mobile polygon,
are rotated about their midpoint), its tangent the contact tangent ``t = (n_y, -n_x)`` of its first
reference contact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from synth._types import Array
from synth.analysis.simulation import penetration_depth
from synth.geometry.contact import ContactGeometry, basic_contact, contact_geometry
from synth.model.polygon import Polygon
from synth.model.problem import ContactSpec, Pose, Problem, Uncertainty
from synth.model.task import Task


def _rot(a: float) -> Array:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class Perturbation:
    """One sampled point of the (scaled) uncertainty set, plus a start-pose error.

    Attributes
    ----------
    mu : float or None
        Friction coefficient of every contact of the plant (None: the nominal coefficients).
    fixed_theta, fixed_shift : tuple of float
        Per fixed polygon: rotation about its pivot [rad] and shift along its tangent [length].
    grasp_theta, grasp_shift : float
        Rigid motion of the mobile polygon in {T}: rotation about its pivot [rad] and shift along
        its tangent [length].
    start_error : (float, float, float)
        ``(dx, dy, dphi)`` added to the start before the re-projection [length, length, rad].
    """

    mu: float | None
    fixed_theta: tuple[float, ...]
    fixed_shift: tuple[float, ...]
    grasp_theta: float
    grasp_shift: float
    start_error: tuple[float, float, float]

    @staticmethod
    def nominal(n_fixed: int) -> Perturbation:
        """No perturbation at all."""
        return Perturbation(None, (0.0,) * n_fixed, (0.0,) * n_fixed, 0.0, 0.0, (0.0, 0.0, 0.0))

    def magnitude(self, u: Uncertainty | None, mu_nominal: float, start_error: Sequence[float]) -> float:
        """Size of the perturbation relative to the unscaled set: the largest of its components,
        each divided by its bound (0 for components whose bound is 0)."""
        parts: list[float] = []
        if u is not None:
            if self.mu is not None and u.mu is not None:
                lo, hi = u.mu
                d = self.mu - mu_nominal
                w = (hi - mu_nominal) if d > 0 else (mu_nominal - lo)
                if w > 0:
                    parts.append(abs(d) / w)
            if u.normal_angle > 0:
                parts += [abs(x) / u.normal_angle for x in (*self.fixed_theta, self.grasp_theta)]
            if u.position > 0:
                parts += [abs(x) / u.position for x in (*self.fixed_shift, self.grasp_shift)]
        parts += [abs(e) / b for e, b in zip(self.start_error, start_error, strict=True) if b > 0]
        return max(parts, default=0.0)


@dataclass(frozen=True)
class Anchors:
    """Where the rigid perturbations act: per fixed polygon a pivot and a unit tangent in {W};
    for the mobile polygon a pivot and a unit tangent in {T}."""

    fixed_pivot: tuple[Array, ...]
    fixed_tangent: tuple[Array, ...]
    mobile_pivot: Array
    mobile_tangent: Array


def anchors(mobile: Polygon, fixed: Sequence[Polygon], refs: Sequence[tuple[ContactSpec, Pose]], rho: float,
            start: Pose) -> Anchors:
    """Pivots and tangents from reference contacts ``(spec, pose)`` (see the module docstring).

    A fixed polygon without reference contacts pivots about its vertex nearest the start's
    reference point, with the direction of the edge leaving that vertex as tangent; a mobile
    polygon without reference contacts pivots about the origin of {T} with tangent ``(1, 0)``.
    """
    pts: list[list[Array]] = [[] for _ in fixed]
    tans: list[Array | None] = [None] * len(fixed)
    mpts: list[Array] = []
    mtan: Array | None = None
    for spec, pose in refs:
        g = contact_geometry_of(mobile, fixed, spec, pose, rho)
        pts[spec.fixed].append(np.asarray(g.c, dtype=float))
        if tans[spec.fixed] is None:
            tans[spec.fixed] = np.asarray(g.t, dtype=float)
        Rt = _rot(-pose.phi)
        mpts.append(Rt @ (g.c - np.array([pose.x, pose.y])))
        if mtan is None:
            mtan = Rt @ g.t
    fp: list[Array] = []
    ft: list[Array] = []
    here = np.array([start.x, start.y])
    for f, poly in enumerate(fixed):
        if pts[f]:
            fp.append(np.mean(pts[f], axis=0))
            t = tans[f]
            assert t is not None
            ft.append(t / float(np.linalg.norm(t)))
        else:
            k = int(np.argmin(np.linalg.norm(poly.vertices - here, axis=1)))
            a, b = poly.edge(k)
            fp.append(np.array(a, dtype=float))
            ft.append((b - a) / float(np.linalg.norm(b - a)))
    mp = np.mean(mpts, axis=0) if mpts else np.zeros(2)
    mt = np.array([1.0, 0.0]) if mtan is None else mtan / float(np.linalg.norm(mtan))
    return Anchors(tuple(fp), tuple(ft), mp, mt)


def contact_geometry_of(mobile: Polygon, fixed: Sequence[Polygon], spec: ContactSpec, pose: Pose,
                        rho: float) -> ContactGeometry:
    """:func:`synth.basic_contact` for ``spec`` with explicit polygons."""
    return basic_contact(mobile, fixed[spec.fixed], spec.type, spec.mobile_index, spec.fixed_index, pose, rho,
                         spec.mu)


def problem_anchors(problem: Problem) -> Anchors:
    """Anchors of a problem: its contacts at the start."""
    return anchors(problem.mobile, problem.fixed, [(c, problem.start) for c in problem.contacts], problem.rho,
                   problem.start)


def perturbed_polygons(mobile: Polygon, fixed: Sequence[Polygon], anc: Anchors,
                       pert: Perturbation) -> tuple[Polygon, tuple[Polygon, ...]]:
    """The mobile polygon (in {T}) and the fixed polygons (in {W}) of the plant."""
    def move(poly: Polygon, pivot: Array, tangent: Array, theta: float, shift: float) -> Polygon:
        if theta == 0.0 and shift == 0.0:
            return poly
        v = (poly.vertices - pivot) @ _rot(theta).T + pivot + shift * tangent
        return Polygon(v)

    m = move(mobile, anc.mobile_pivot, anc.mobile_tangent, pert.grasp_theta, pert.grasp_shift)
    fs = tuple(move(f, anc.fixed_pivot[k], anc.fixed_tangent[k], pert.fixed_theta[k], pert.fixed_shift[k])
               for k, f in enumerate(fixed))
    return m, fs


def project_pose(problem: Problem, specs: Sequence[ContactSpec], pose: Pose, iterations: int = 30) -> Pose:
    """Newton projection of ``pose`` onto ``g_k = 0`` for the contacts ``specs`` of ``problem``.

    Gaps are the exact ones of :func:`synth.contact_geometry`; the Jacobian is ``n'`` (the gradient
    of the gap in ``(x, y, q)``); each step is the minimum-norm correction.
    """
    if not specs:
        return pose
    rho = problem.rho
    p = pose.generalized(rho)
    for _ in range(iterations):
        ps = Pose.from_generalized(p, rho)
        gs = [contact_geometry(problem, s, ps) for s in specs]
        r = np.array([g.gap for g in gs])
        if float(np.max(np.abs(r))) <= 1e-14 * problem.size:
            break
        J = np.array([g.n_prime for g in gs])
        p = p - np.linalg.lstsq(J, r, rcond=None)[0]
    return Pose.from_generalized(p, rho)


def start_defect(problem: Problem, specs: Sequence[ContactSpec], pose: Pose) -> str | None:
    """Why ``pose`` is not a valid start for ``specs`` in ``problem`` (None when it is): a listed
    contact does not hold (``|gap| > tol``) or lies outside its edge, or the polygons overlap."""
    tol = problem.tol
    for s in specs:
        g = contact_geometry(problem, s, pose)
        if abs(g.gap) > tol:
            return f"{s.describe()} has gap {g.gap:.3g}"
        if not g.inside_edge(tol):
            return f"{s.describe()} lies outside its edge (edge parameter {g.edge_param:.4g})"
    pen = penetration_depth(problem, pose)
    if pen > tol:
        return f"the polygons overlap by {pen:.3g}"
    return None


def with_friction(problem: Problem, mu: float | None) -> Problem:
    """``problem`` with every contact's friction (and the default) set to ``mu`` (None: unchanged)."""
    if mu is None:
        return problem
    return replace(problem, mu=mu, contacts=tuple(replace(c, mu=mu) for c in problem.contacts))


def plant_problem(problem: Problem, pert: Perturbation, anc: Anchors | None = None) -> Problem:
    """The plant of ``problem`` under ``pert``: perturbed polygons and friction, and the start
    moved by the start error and re-projected onto the listed contacts (not checked; see
    :func:`start_defect`)."""
    anc = problem_anchors(problem) if anc is None else anc
    mobile, fixed = perturbed_polygons(problem.mobile, problem.fixed, anc, pert)
    world = with_friction(replace(problem, mobile=mobile, fixed=fixed, uncertainty=None,
                                  name=f"{problem.name} (plant)"), pert.mu)
    dx, dy, dphi = pert.start_error
    s0 = Pose(problem.start.x + dx, problem.start.y + dy, problem.start.phi + dphi)
    return replace(world, start=project_pose(world, world.contacts, s0))


def goal_offset(model: Problem, plant: Problem) -> float:
    """Distance in ``(x, y, q)`` from the model's goal to the nearest configuration where the
    plant's listed contacts hold (the goal projected onto the plant's contact manifold): the part of
    the final error that no controller can remove [length]."""
    g = project_pose(plant, plant.contacts, model.goal)
    return float(np.linalg.norm(g.generalized(model.rho) - model.p2))


def sample_perturbation(u: Uncertainty | None, mu_nominal: float, n_fixed: int, start_error: Sequence[float],
                        rng: np.random.Generator, scale: float = 1.0) -> Perturbation:
    """Draw a perturbation uniformly from the uncertainty set ``u`` scaled by ``scale`` about the
    nominal values, and a start error uniformly from ``scale * [-start_error, start_error]``.

    The draws are always made in the same order with the same count, whatever is zero, so that a
    sample's stream does not depend on the problem's bounds.
    """
    us = None if u is None else u.scaled(scale, mu_nominal)
    e = scale * np.asarray(start_error, dtype=float)
    r_mu = float(rng.uniform())
    r_th = rng.uniform(-1.0, 1.0, n_fixed)
    r_sh = rng.uniform(-1.0, 1.0, n_fixed)
    r_g = rng.uniform(-1.0, 1.0, 2)
    r_e = rng.uniform(-1.0, 1.0, 3)
    mu = None
    a = d = 0.0
    if us is not None:
        a, d = us.normal_angle, us.position
        if us.mu is not None:
            lo, hi = max(0.0, us.mu[0]), us.mu[1]
            mu = lo + r_mu * (hi - lo)
    return Perturbation(mu, tuple(float(a * x) for x in r_th), tuple(float(d * x) for x in r_sh),
                        float(a * r_g[0]), float(d * r_g[1]), (float(e[0] * r_e[0]), float(e[1] * r_e[1]),
                                                                 float(e[2] * r_e[2])))


def default_start_error(u: Uncertainty | None) -> tuple[float, float, float]:
    """The default start-pose error ``(position, position, normal_angle)`` of the uncertainty set."""
    if u is None:
        return (0.0, 0.0, 0.0)
    return (u.position, u.position, u.normal_angle)


def task_anchors(task: Task) -> Anchors:
    """Anchors of a task: the declared contacts of every contact step at that step's goal."""
    refs = [(c, s.goal) for s in task.steps for c in s.contacts]
    return anchors(task.base.mobile, task.base.fixed, refs, task.base.rho, task.start)


def plant_task(task: Task, pert: Perturbation, anc: Anchors | None = None) -> Task:
    """The plant of ``task`` under ``pert``: perturbed polygons and friction, the start moved by
    the start error and re-projected onto the first step's contacts (if any)."""
    anc = task_anchors(task) if anc is None else anc
    mobile, fixed = perturbed_polygons(task.base.mobile, task.base.fixed, anc, pert)
    dx, dy, dphi = pert.start_error
    s0 = Pose(task.start.x + dx, task.start.y + dy, task.start.phi + dphi)
    world = task.with_world(mobile, fixed, pert.mu, s0)
    first = world.step_problem(0, s0)
    return world.with_world(mobile, fixed, None, project_pose(first, first.contacts, s0))


def task_goal_offsets(model: Task, plant: Task) -> list[float]:
    """Per step, the model-plant goal offset of :func:`goal_offset` for contact steps that end at
    their goal (``until = "goal"``), 0 for the others."""
    out = []
    for k, s in enumerate(model.steps):
        if s.free or s.until != "goal":
            out.append(0.0)
            continue
        out.append(goal_offset(model.step_problem(k), plant.step_problem(k)))
    return out



@dataclass(frozen=True)
class PlantSample:
    """A drawn plant: the perturbation, the plant (a problem or a task, whose start is the valid
    perturbed start), how many draws it took to get a valid start, and the per-step goal offsets
    (one entry for a problem)."""

    perturbation: Perturbation
    plant: Problem | Task
    attempts: int
    goal_offsets: tuple[float, ...]


def draw_plant(source: Problem | Task, rng: np.random.Generator, *, scale: float = 1.0,
               start_error: Sequence[float] | None = None, max_attempts: int = 100) -> PlantSample:
    """Draw perturbations until the re-projected start is valid (:func:`start_defect`).

    Raises
    ------
    RuntimeError
        When ``max_attempts`` draws all give an invalid start (the set is too large for the
        contact situation).
    """
    base = source.base if isinstance(source, Task) else source
    se = default_start_error(base.uncertainty) if start_error is None else tuple(start_error)
    anc = task_anchors(source) if isinstance(source, Task) else problem_anchors(source)
    why = None
    for k in range(1, max_attempts + 1):
        pert = sample_perturbation(base.uncertainty, base.mu, len(base.fixed), se, rng, scale)
        if isinstance(source, Task):
            tp = plant_task(source, pert, anc)
            first = tp.step_problem(0)
            why = start_defect(first, first.contacts, tp.start)
            if why is None:
                return PlantSample(pert, tp, k, tuple(task_goal_offsets(source, tp)))
        else:
            pp = plant_problem(source, pert, anc)
            why = start_defect(pp, pp.contacts, pp.start)
            if why is None:
                return PlantSample(pert, pp, k, (goal_offset(source, pp),))
    raise RuntimeError(f"{base.path}: no valid perturbed start in {max_attempts} draws (last: {why})")
