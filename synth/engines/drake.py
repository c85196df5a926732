"""Drake as a plant: a :class:`synth.engines.world.World` as a discrete MultibodyPlant (SAP, point contact).

The model (``docs/engines.md`` gives the reasons):

- the body on a :class:`pydrake.multibody.tree.PlanarJoint` (``q = (x, y, phi)`` in {W}), mass ``m``, inertia
  ``m rho^2`` about z, centre of mass at the origin of {T}; no gravity;
- point contact gives one contact point per pair of geometries, so a face (two basic contacts) needs two pairs:
  every convex polygon corner is its own small *corner* geometry (the triangle of the corner and the points
  ``epsilon`` along its two edges, ``epsilon = CORNER * min(size, edge lengths)``), and the collisions are filtered
  to mobile corners against fixed pieces (the type-B contacts: mobile vertex on a fixed edge) and fixed corners
  against mobile pieces (the type-A contacts); pieces never collide with pieces, nor corners with corners. Every
  geometry is a convex prism ``thickness`` thick;
- friction per geometry (Drake combines two as ``2 mu1 mu2 / (mu1 + mu2)``): a listed contact's ``mu`` on both of
  its geometries, the default ``mu`` on the others; a geometry in two listed contacts with different ``mu`` cannot
  be represented (:class:`synth.engines.EngineError`);
- contact stiffness ``k = m / contact_time^2`` (the contact time constant of MuJoCo's model) on both geometries as
  ``2 k`` (in series: ``k``), SAP's relaxation time ``contact_time`` on each;
- the damping controller ``tau = K (theta_dot_c - theta_dot)``, ``K = S B S``: the diagonal of ``K`` as the joint's
  damping (integrated implicitly by SAP), the rest ``K theta_dot_c - (K - diag K) theta_dot`` as an applied
  generalized force from a constant source and a matrix gain on the plant's state (C++ systems, no Python per step).
"""

from __future__ import annotations

import importlib.metadata
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydrake.geometry import (
    AddContactMaterial,
    CollisionFilterDeclaration,
    Convex,
    GeometrySet,
    ProximityProperties,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import PlanarJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, MatrixGain

from synth.engines import EngineError
from synth.engines.convex import piece_of_edge, reflex_vertices
from synth.engines.world import World
from synth.model.kinds import kind
from synth.model.problem import ContactSpec, Pose

Array = NDArray[np.float64]

#: Corner geometries reach this fraction of ``min(size, adjacent edge lengths)`` along their two edges.
CORNER = 0.01


def engine_version() -> str:
    """Drake's version (of the ``drake`` wheel)."""
    return importlib.metadata.version("drake")


def _prism(vertices: Array, h: float) -> Array:
    """The 3 x 2k points of the polygon ``vertices`` (shape ``(k, 2)``) extruded to ``z in [-h/2, h/2]``."""
    v = np.asarray(vertices, dtype=float)
    lo = np.column_stack([v, np.full(len(v), -0.5 * h)])
    hi = np.column_stack([v, np.full(len(v), 0.5 * h)])
    return np.vstack([lo, hi]).T.copy()


def corners(vertices: Array, size: float) -> dict[int, Array]:
    """The corner triangles (shape ``(3, 2)``) of the convex (not reflex) vertices of a counter-clockwise polygon."""
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    reflex = set(reflex_vertices(v))
    out = {}
    for k in range(n):
        if k in reflex:
            continue
        a, b = v[k - 1] - v[k], v[(k + 1) % n] - v[k]
        la, lb = float(np.hypot(*a)), float(np.hypot(*b))
        eps = CORNER * min(size, la, lb)
        out[k] = np.array([v[k], v[k] + eps * b / lb, v[k] + eps * a / la])
    return out


def _pieces_of(world: World) -> tuple[list[list[int]], list[list[list[int]]]]:
    """The pieces as vertex-index lists (the World keeps their coordinates; recompute the indices)."""
    from synth.engines.convex import convex_pieces

    return (convex_pieces(world.mobile_polygon), [convex_pieces(f) for f in world.fixed_polygons])


def geometry_friction(world: World) -> dict[tuple[str, int, int], float]:
    """``mu`` per geometry: keys ``("mobile-corner", vertex, 0)``, ``("fixed-piece", polygon, piece)``,
    ``("mobile-piece", piece, 0)``, ``("fixed-corner", polygon, vertex)`` (see the module docstring)."""
    mobile, fixed = _pieces_of(world)
    got: dict[tuple[str, int, int], tuple[float, ContactSpec]] = {}

    def put(key: tuple[str, int, int], c: ContactSpec) -> None:
        if key in got and got[key][0] != c.mu:
            other = got[key][1]
            raise EngineError(f"Drake gives friction per geometry: contacts {other.describe()} (mu {other.mu}) and "
                              f"{c.describe()} (mu {c.mu}) share the geometry {key[0]} {key[1:]}; give them the same "
                              "mu")
        got[key] = (c.mu, c)

    nm = len(world.mobile_polygon)
    for c in world.contacts:
        nf = len(world.fixed_polygons[c.fixed])
        if kind(c.type).mobile_feature == "vertex":  # type B
            put(("mobile-corner", c.mobile_index, 0), c)
            put(("fixed-piece", c.fixed, piece_of_edge(fixed[c.fixed], c.fixed_index, nf)), c)
        else:
            put(("mobile-piece", piece_of_edge(mobile, c.mobile_index, nm), 0), c)
            put(("fixed-corner", c.fixed, c.fixed_index), c)
    return {k: v for k, (v, _) in got.items()}


class DrakePlant:
    """A :class:`synth.engines.plant.Plant` on Drake (see the module docstring)."""

    name = "drake"

    def __init__(self, world: World, label: str = "synth") -> None:
        self.world = world
        s = world.settings
        h = s.thickness
        mu_of = geometry_friction(world)
        builder = DiagramBuilder()
        config = MultibodyPlantConfig(time_step=s.timestep, discrete_contact_approximation="sap",
                                      contact_model="point")
        plant, scene_graph = AddMultibodyPlant(config, builder)
        inertia = UnitInertia(world.rho**2, world.rho**2, world.rho**2)
        body = plant.AddRigidBody("mobile", SpatialInertia(s.mass, np.zeros(3), inertia))
        K = world.joint_damping
        self._joint = plant.AddJoint(PlanarJoint("planar", plant.world_frame(), body.body_frame(),
                                                 np.array(np.diag(K))))
        k = s.mass / s.contact_time**2

        def props(mu: float) -> ProximityProperties:
            p = ProximityProperties()
            AddContactMaterial(None, 2.0 * k, CoulombFriction(mu, mu), p)
            p.AddProperty("material", "relaxation_time", s.contact_time)
            return p

        mobile_pieces, mobile_corners, fixed_pieces, fixed_corners = [], [], [], []
        for i, v in enumerate(world.mobile_pieces):
            mu = mu_of.get(("mobile-piece", i, 0), world.mu)
            mobile_pieces.append(plant.RegisterCollisionGeometry(
                body, RigidTransform(), Convex(_prism(v, h), f"mobile{i}"), f"mobile{i}", props(mu)))
        for vtx, tri in corners(world.mobile_polygon, s.size).items():
            mu = mu_of.get(("mobile-corner", vtx, 0), world.mu)
            mobile_corners.append(plant.RegisterCollisionGeometry(
                body, RigidTransform(), Convex(_prism(tri, h), f"mobile-corner{vtx}"), f"mobile-corner{vtx}",
                props(mu)))
        count: dict[int, int] = {}
        for f, v in world.fixed_pieces:
            j = count.setdefault(f, 0)
            count[f] = j + 1
            mu = mu_of.get(("fixed-piece", f, j), world.mu)
            fixed_pieces.append(plant.RegisterCollisionGeometry(
                plant.world_body(), RigidTransform(), Convex(_prism(v, h), f"fixed{f}.{j}"), f"fixed{f}.{j}",
                props(mu)))
        for f, poly in enumerate(world.fixed_polygons):
            for vtx, tri in corners(poly, s.size).items():
                mu = mu_of.get(("fixed-corner", f, vtx), world.mu)
                fixed_corners.append(plant.RegisterCollisionGeometry(
                    plant.world_body(), RigidTransform(), Convex(_prism(tri, h), f"fixed{f}-corner{vtx}"),
                    f"fixed{f}-corner{vtx}", props(mu)))
        plant.Finalize()
        manager = scene_graph.collision_filter_manager()
        manager.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(mobile_pieces),
                                                                  GeometrySet(fixed_pieces)))
        manager.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(mobile_corners),
                                                                  GeometrySet(fixed_corners)))
        # the off-diagonal damping and the command: tau = K theta_dot_c - (K - diag K) theta_dot
        off = K - np.diag(np.diag(K))
        self._source = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
        gain = builder.AddSystem(MatrixGain(np.hstack([np.zeros((3, 3)), -off])))
        adder = builder.AddSystem(Adder(2, 3))
        builder.Connect(plant.get_state_output_port(), gain.get_input_port())
        builder.Connect(gain.get_output_port(), adder.get_input_port(0))
        builder.Connect(self._source.get_output_port(), adder.get_input_port(1))
        builder.Connect(adder.get_output_port(), plant.get_applied_generalized_force_input_port())
        self._diagram = builder.Build()
        self._plant = plant
        self._K = K
        self._simulator = Simulator(self._diagram)
        self._context = self._simulator.get_mutable_context()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._source_context = self._source.GetMyMutableContextFromRoot(self._context)
        self._h = s.timestep
        self._steps = 0
        self.label = label
        self.reset(Pose(0.0, 0.0, 0.0))

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`reset` [s]."""
        return self._steps * self._h

    @property
    def timestep(self) -> float:
        """The plant's discrete time step [s]."""
        return self._h

    def reset(self, pose: Pose) -> None:
        """The body at ``pose``, at rest, at time 0, with a zero command."""
        self._context.SetTime(0.0)
        self._steps = 0
        self._plant.SetPositions(self._plant_context, np.array([pose.x, pose.y, pose.phi]))
        self._plant.SetVelocities(self._plant_context, np.zeros(3))
        self.set_command(np.zeros(3))
        self._simulator.Initialize()

    def set_command(self, v_c: Array) -> None:
        """Commanded velocity ``(v_x, v_y, v_q)``: the source's value ``K S^-1 v_c``."""
        w = self.world.joint_velocity(np.asarray(v_c, dtype=float))
        self._source.get_mutable_source_value(self._source_context).set_value(self._K @ w)

    def step(self, n: int) -> None:
        """Advance ``n`` discrete steps."""
        self._steps += int(n)
        self._simulator.AdvanceTo(self._steps * self._h)

    def pose(self) -> Pose:
        """The joint's positions as a pose."""
        x, y, phi = self._plant.GetPositions(self._plant_context).tolist()
        return Pose(x, y, phi)

    def velocity(self) -> Array:
        """``S theta_dot``: the generalized velocity."""
        return self.world.generalized_velocity(self._plant.GetVelocities(self._plant_context))

    def contact_count(self) -> int:
        """Number of point contacts at the current state."""
        port = self._plant.get_contact_results_output_port()
        results: Any = port.Eval(self._plant_context)
        return int(results.num_point_pair_contacts())


def plant(world: World, label: str = "synth") -> DrakePlant:
    """The Drake plant of ``world``."""
    return DrakePlant(world, label)
