"""Engine settings derived from the problem, never tuned per problem (reasons: ``docs/engines.md``).

Everything follows from one time scale of the motion,

    ``T = min(|p2 - p1| / speed, size / max(speed, push))`` [s],

the time the motion takes, or the time to cover the object's own size at the fastest commanded rate
if that is shorter (a long motion must not get coarse steps). With it:

- the mass ``m = MASS_TIME * T * lambda_min(B)`` [force s^2 / length]: the slowest velocity transient of the
  damped body, ``m / lambda_min(B)``, lasts ``MASS_TIME * T`` (inertia negligible, as the quasi-static model
  assumes), and the rotational inertia ``m rho^2`` (``q = rho phi`` makes the mass matrix ``m I`` in ``(x, y, q)``);
- the contact time constant ``CONTACT_TIME * T`` with damping ratio 1 (critically damped, no bouncing);
- the time step ``TIMESTEP * T``: ten steps per contact time constant and per velocity transient;
- the prism thickness ``THICKNESS * size`` (the third dimension plays no role, joints are planar).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from synth.errors import InputError

#: Velocity transient ``m / lambda_min(B)`` as a fraction of ``T``.
MASS_TIME = 5e-4
#: Contact time constant as a fraction of ``T``.
CONTACT_TIME = 5e-4
#: Time step as a fraction of ``T``.
TIMESTEP = 5e-5
#: Prism thickness (extrusion out of the plane) as a fraction of ``size``.
THICKNESS = 0.1


@dataclass(frozen=True)
class EngineSettings:
    """The derived settings of one engine run (see the module docstring).

    Attributes
    ----------
    time_scale : float
        ``T`` [s].
    timestep : float
        Engine time step [s].
    contact_time : float
        Contact time constant [s] (MuJoCo ``solref[0]``; Drake: the stiffness ``m / contact_time^2``).
    damping_ratio : float
        Contact damping ratio (MuJoCo ``solref[1]``).
    mass : float
        Mass of the mobile body [force s^2 / length]; its inertia about the origin of {T} is ``mass rho^2``.
    thickness : float
        Extrusion of the polygons along z [length].
    size : float
        The mobile polygon's diameter [length].
    """

    time_scale: float
    timestep: float
    contact_time: float
    damping_ratio: float
    mass: float
    thickness: float
    size: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form."""
        return {k: float(getattr(self, k)) for k in ("time_scale", "timestep", "contact_time", "damping_ratio",
                                                     "mass", "thickness", "size")}


def time_scale(distance: float, speed: float, push: float, size: float) -> float:
    """``T = min(distance / speed, size / max(speed, push))`` [s] (a zero distance counts as no limit)."""
    t_size = size / max(speed, push)
    return min(distance / speed, t_size) if distance > 0 else t_size


def derive_settings(damping: np.ndarray, size: float, T: float, *, mass_time: float = MASS_TIME,
                    contact_time: float = CONTACT_TIME, timestep: float = TIMESTEP,
                    thickness: float = THICKNESS) -> EngineSettings:
    """The settings for damping ``B`` (generalized coordinates), mobile size [length] and time scale ``T`` [s];
    the fractions default to the module's constants (other values only to measure what they change)."""
    if not (math.isfinite(T) and T > 0):
        raise InputError(f"the time scale T = {T!r} must be a finite number > 0 [s]")
    lam_min = float(np.linalg.eigvalsh(np.asarray(damping, dtype=float))[0])
    return EngineSettings(time_scale=T, timestep=timestep * T, contact_time=contact_time * T, damping_ratio=1.0,
                          mass=mass_time * T * lam_min, thickness=thickness * size, size=size)
