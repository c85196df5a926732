"""What synth asks of an engine plant (both engines implement it).

A plant holds the mobile body on planar joints ``(x, y, phi)`` under the damping controller
``f = B (v_c - v)``; synth reads poses and velocities and sets the commanded velocity ``v_c``, all in
generalized coordinates ``(x, y, q = rho phi)`` as everywhere in synth.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from synth.engines.world import World
from synth.model.problem import Pose

Array = NDArray[np.float64]


class Plant(Protocol):
    """An engine model of a problem's world, stepped in time."""

    #: Engine name (``"mujoco"``, ``"drake"``).
    name: str
    world: World

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`reset` [s]."""
        ...

    @property
    def timestep(self) -> float:
        """The engine's time step [s]."""
        ...

    def reset(self, pose: Pose) -> None:
        """Put the body at ``pose`` at rest, time 0, command zero."""
        ...

    def set_command(self, v_c: Array) -> None:
        """The commanded velocity ``v_c = (v_x, v_y, v_q)`` [length/s] of the damping controller, from now on."""
        ...

    def step(self, n: int) -> None:
        """Advance ``n >= 1`` time steps."""
        ...

    def pose(self) -> Pose:
        """The body's pose now."""
        ...

    def velocity(self) -> Array:
        """The body's velocity now, generalized ``(v_x, v_y, v_q)`` [length/s], shape ``(3,)``."""
        ...
