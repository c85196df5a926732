"""MuJoCo as a plant: a :class:`synth.engines.world.World` as an MJCF model, stepped by ``mj_step``.

The model (``docs/engines.md`` gives the reason for every setting):

- every convex piece of a polygon is a mesh prism, ``thickness`` thick along z; the fixed pieces are static
  world geoms, the mobile pieces geoms of one body;
- the body sits on slide-x, slide-y and hinge-z joints (in this order: ``qpos = (x, y, phi)`` in {W}, the hinge
  at the origin of {T}); mass ``m``, inertia ``m rho^2`` about z, centre of mass at the origin of {T}; no gravity;
- collisions only through explicit ``<pair>``s (every geom has ``contype = conaffinity = 0``), one per
  (mobile piece, fixed piece), each with its friction (:attr:`World.friction`), condim 3, margin 0,
  ``solref = (contact_time, damping_ratio)``, constant impedance ``solimp = (0.99, 0.99, ...)`` (the constraint
  follows its reference dynamics to 1 %, at any penetration and in any unit of length);
- the damping controller ``tau = K (theta_dot_c - theta_dot)``, ``K = S B S = sum_j lambda_j e_j e_j^T``, as three
  fixed tendons ``L_j = e_j . theta`` each driven by a velocity actuator of gain ``lambda_j`` with control
  ``e_j . theta_dot_c``: the tendon force ``lambda_j (e_j . theta_dot_c - e_j . theta_dot)`` acts on the joints
  as ``e_j`` times itself, and the three sum to ``K (theta_dot_c - theta_dot)``. ``mj_step`` runs any number
  of steps without Python;
- options: elliptic friction cone with ``impratio = 10`` (friction rows ten times harder than the normal one:
  a tenth of the soft friction's creep), Newton solver, ``implicitfast`` integration (the actuators' damping is
  integrated implicitly), ``noslip_iterations = 0``, multi-point convex collisions (``multiccd``) with the
  penetration computed to ``1e-10 size`` (``ccd_tolerance``; MuJoCo's default ``1e-6`` is absolute).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from synth.engines.world import World
from synth.model.problem import Pose

Array = NDArray[np.float64]


def engine_version() -> str:
    """MuJoCo's version string."""
    return str(mujoco.__version__)


@dataclass(frozen=True)
class MujocoOptions:
    """Solver options of the MuJoCo model; the defaults are the derived settings of ``docs/engines.md``
    (the other values exist to measure what they cost: ``benchmarks/bench_engines.py``)."""

    cone: str = "elliptic"
    solver: str = "Newton"
    integrator: str = "implicitfast"
    noslip_iterations: int = 0
    margin: float = 0.0              # as a fraction of size
    softness: float = 1.0            # contact time constant multiplied by this
    impratio: float = 10.0
    ccd_tolerance: float = 1e-10     # as a fraction of size
    solimp: tuple[float, float, float, float, float] = (0.99, 0.99, 0.001, 0.5, 2.0)  # width as a fraction of size
    iterations: int = 100
    tolerance: float = 1e-10
    multiccd: bool = True
    extra: dict[str, Any] = field(default_factory=dict)


def _floats(values: Any) -> str:
    return " ".join(repr(float(v)) for v in values)


def _prism(vertices: Array, h: float) -> str:
    """Mesh vertices of the polygon ``vertices`` (shape ``(k, 2)``) extruded to ``z in [-h/2, h/2]``."""
    pts = [(x, y, z) for z in (-0.5 * h, 0.5 * h) for x, y in vertices.tolist()]
    return _floats(v for p in pts for v in p)


def mjcf(world: World, name: str = "synth", options: MujocoOptions | None = None) -> str:
    """The MJCF document (XML text) of ``world`` (see the module docstring)."""
    o = MujocoOptions() if options is None else options
    s = world.settings
    h = s.thickness
    m = s.mass
    inertia = m * world.rho**2
    tc = o.softness * s.contact_time
    solimp = (o.solimp[0], o.solimp[1], o.solimp[2] * s.size, o.solimp[3], o.solimp[4])
    assets = [f'    <mesh name="mobile{i}" vertex="{_prism(p, h)}"/>' for i, p in enumerate(world.mobile_pieces)]
    assets += [f'    <mesh name="fixed{j}" vertex="{_prism(p, h)}"/>' for j, (_, p) in enumerate(world.fixed_pieces)]
    fixed = [f'    <geom name="fixed{j}" type="mesh" mesh="fixed{j}" contype="0" conaffinity="0" rgba=".6 .6 .6 1"/>'
             for j in range(len(world.fixed_pieces))]
    mobile = [f'      <geom name="mobile{i}" type="mesh" mesh="mobile{i}" contype="0" conaffinity="0" '
              f'rgba=".2 .4 .8 1"/>' for i in range(len(world.mobile_pieces))]
    pairs = [f'    <pair geom1="mobile{i}" geom2="fixed{j}" condim="3" friction="{_floats((mu, mu, 0, 0, 0))}" '
             f'solref="{_floats((tc, s.damping_ratio))}" solimp="{_floats(solimp)}" margin="{o.margin * s.size!r}" '
             f'gap="0"/>' for (i, j), mu in sorted(world.friction.items())]
    tendons, actuators = [], []
    for k, (lam, e) in enumerate(zip(world.damper_gains, world.damper_axes, strict=True)):
        coefs = "".join(f'<joint joint="{jn}" coef="{float(c)!r}"/>' for jn, c in zip(("x", "y", "phi"), e,
                                                                                      strict=True))
        tendons.append(f'    <fixed name="damper{k}">{coefs}</fixed>')
        actuators.append(f'    <velocity name="damper{k}" tendon="damper{k}" kv="{float(lam)!r}"/>')
    flags = '<flag multiccd="enable"/>' if o.multiccd else ""
    extra = "".join(f' {k}="{v}"' for k, v in o.extra.items())
    return f"""<mujoco model="{name.replace('"', "'")}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{s.timestep!r}" gravity="0 0 0" integrator="{o.integrator}" cone="{o.cone}" solver="{o.solver}"
          iterations="{o.iterations}" tolerance="{o.tolerance!r}" noslip_iterations="{o.noslip_iterations}"
          impratio="{o.impratio!r}" ccd_tolerance="{o.ccd_tolerance * s.size!r}"{extra}>{flags}</option>
  <asset>
{chr(10).join(assets)}
  </asset>
  <worldbody>
{chr(10).join(fixed)}
    <body name="mobile">
      <joint name="x" type="slide" axis="1 0 0" pos="0 0 0"/>
      <joint name="y" type="slide" axis="0 1 0" pos="0 0 0"/>
      <joint name="phi" type="hinge" axis="0 0 1" pos="0 0 0"/>
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="{_floats((inertia, inertia, inertia))}"/>
{chr(10).join(mobile)}
    </body>
  </worldbody>
  <contact>
{chr(10).join(pairs)}
  </contact>
  <tendon>
{chr(10).join(tendons)}
  </tendon>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
</mujoco>
"""


class MujocoPlant:
    """A :class:`synth.engines.plant.Plant` on MuJoCo (see the module docstring)."""

    name = "mujoco"

    def __init__(self, world: World, label: str = "synth", options: MujocoOptions | None = None) -> None:
        self.world = world
        self.options = MujocoOptions() if options is None else options
        self.xml = mjcf(world, label, self.options)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self._axes = world.damper_axes
        self.reset(Pose(0.0, 0.0, 0.0))

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`reset` [s]."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """``opt.timestep`` [s]."""
        return float(self.model.opt.timestep)

    def reset(self, pose: Pose) -> None:
        """The body at ``pose``, at rest, at time 0, with a zero command."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = (pose.x, pose.y, pose.phi)
        self.data.qvel[:] = 0.0
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_command(self, v_c: Array) -> None:
        """Commanded velocity ``(v_x, v_y, v_q)``: the actuator controls ``e_j . S^-1 v_c``."""
        self.data.ctrl[:] = self._axes @ self.world.joint_velocity(np.asarray(v_c, dtype=float))

    def step(self, n: int) -> None:
        """``n`` calls of ``mj_step`` in one (C-side) loop."""
        mujoco.mj_step(self.model, self.data, int(n))

    def pose(self) -> Pose:
        """``qpos`` as a pose."""
        x, y, phi = self.data.qpos.tolist()
        return Pose(x, y, phi)

    def velocity(self) -> Array:
        """``S qvel``: the generalized velocity."""
        return self.world.generalized_velocity(self.data.qvel)

    def deepest_contact(self) -> float:
        """The largest penetration among MuJoCo's current contacts [length] (0 without contacts)."""
        n = int(self.data.ncon)
        return max(0.0, -float(np.min(self.data.contact.dist[:n]))) if n else 0.0

    def contact_count(self) -> int:
        """Number of contacts MuJoCo generated at the last step."""
        return int(self.data.ncon)


def plant(world: World, label: str = "synth", options: MujocoOptions | None = None) -> MujocoPlant:
    """The MuJoCo plant of ``world``."""
    return MujocoPlant(world, label, options)


__all__ = ["MujocoOptions", "MujocoPlant", "engine_version", "mjcf", "plant"]
