"""The contact state: what the forward model and the commands need at one configuration."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from synth._types import Array
from synth.geometry.contact import ContactGeometry, contact_geometry
from synth.model.problem import ContactSpec, Pose, Problem, check_pose, check_problem, check_specs


@dataclass(frozen=True)
class ContactState:
    """Active basic contacts at one configuration, with the damping matrix.

    Attributes
    ----------
    contacts : tuple of ContactGeometry
        The active contacts, in problem order.
    damping : array, shape (3, 3)
        ``B``, symmetric positive definite, generalized coordinates.
    pose : Pose
        The configuration.
    rho : float
        Radius of gyration [length].
    """

    contacts: tuple[ContactGeometry, ...]
    damping: Array
    pose: Pose
    rho: float

    @classmethod
    def with_inverse(cls, contacts: tuple[ContactGeometry, ...], damping: Array, pose: Pose, rho: float,
                     W: Array) -> ContactState:
        """A state whose ``B^-1`` is already known (``W``, e.g. computed once per simulation)."""
        if cls is ContactState and _DIRECT:  # the fields as __init__ sets them, without its object.__setattr__
            out = _new(cls)
            _setattr(out, "__dict__", {"contacts": contacts, "damping": damping, "pose": pose, "rho": rho, "W": W})
            return out
        out = cls(contacts, damping, pose, rho)
        out.__dict__["W"] = W
        return out

    def with_damping_scaled(self, factor: float) -> ContactState:
        """The same contacts with ``B`` scaled by ``factor`` (``B^-1`` by ``1 / factor``): the state in
        units where the damping is of order one (the QP is posed there, :mod:`synth.commands.qp.tracking`)."""
        out = ContactState(self.contacts, self.damping * factor, self.pose, self.rho)
        out.__dict__["W"] = self.W / factor
        return out

    @cached_property
    def W(self) -> Array:
        """``B^-1``, shape ``(3, 3)`` (computed once per state)."""
        return np.asarray(np.linalg.inv(self.damping), dtype=float)

    @cached_property
    def W_rows(self) -> tuple[tuple[float, float, float], ...]:
        """``B^-1`` as rows of plain floats (for the hot paths; computed once per state)."""
        return tuple(tuple(r) for r in self.W.tolist())

    @cached_property
    def frame_rows(self) -> Array:
        """Per contact ``(n'_x, n'_y, n'_q, v_f_x, v_f_y, v_f_q, mu)``, shape ``(k, 7)`` (computed once per
        state; the scenario QP stacks these)."""
        return np.array([(g.nx, g.ny, g.nq / g.rho, g.ny, -g.nx, g.vq / g.rho, g.mu)
                         for g in (geo.scalars for geo in self.contacts)]).reshape(-1, 7)

    @property
    def N(self) -> Array:
        """Generalized normals ``n'_k`` as columns, shape ``(3, k)``."""
        return np.array([g.n_prime for g in self.contacts]).reshape(-1, 3).T

    @property
    def F(self) -> Array:
        """Generalized friction vectors ``v_f_k`` as columns, shape ``(3, k)``."""
        return np.array([g.v_f for g in self.contacts]).reshape(-1, 3).T

    @property
    def mu(self) -> Array:
        """Friction coefficients, shape ``(k,)``."""
        return np.array([g.mu for g in self.contacts], dtype=float)


_new = object.__new__
_setattr = object.__setattr__
_DIRECT = (tuple(f.name for f in dataclasses.fields(ContactState)) == ("contacts", "damping", "pose", "rho")
           and not hasattr(ContactState, "__slots__") and not hasattr(ContactState, "__post_init__"))


def contact_state(problem: Problem, pose: Pose | None = None,
                  contacts: tuple[ContactSpec, ...] | None = None) -> ContactState:
    """The :class:`ContactState` of ``problem`` at ``pose`` (default: the start) with ``contacts``
    (default: the problem's contacts)."""
    check_problem(problem)
    pose = problem.start if pose is None else check_pose(pose)
    specs = problem.contacts if contacts is None else check_specs(problem, contacts)
    gs = tuple(contact_geometry(problem, s, pose) for s in specs)
    return ContactState(gs, problem.damping, pose, problem.rho)
