"""The paper's closed-form command ``v_c = v_t + v_f`` (Props. 5-8), with the errata corrected.

One contact (Prop. 6): ``v_f = -push * e_minus`` if ``v_t . t_p > 0``, else ``-push * e_plus``.
Two contacts (Prop. 8): ``v_f = -push * unit(beta_i e_i + beta_j e_j)`` with each ``e_k`` chosen
the same way. Cone edges are ``unit(n' +- mu v_f)`` from the unnormalized ``n'``;
``paper_literal=True`` reproduces the printed formulas (eq. 12 as printed, cone from ``n_hat``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import vec3
from .command import Command, desired_velocity_t, mode_of_slip
from .errors import IllPosedError
from .problem import ContactSpec, Pose, Problem
from .state import ContactState, contact_state

Array = NDArray[np.float64]


def closed_form_from_state(state: ContactState, p2: Array, speed: float, push: float,
                           beta: tuple[float, float] = (1.0, 1.0), *, paper_literal: bool = False,
                           tol: float = 1e-12, predict: bool = True) -> Command:
    """Closed-form command at a prepared contact state.

    Parameters
    ----------
    state : ContactState
        One or two active contacts.
    p2 : array (3,)
        Goal ``(x, y, q)`` [length].
    speed, push : float
        ``|v_t|`` and ``|v_f|`` [length/s].
    beta : (float, float)
        Prop. 8 weights, positive.
    paper_literal : bool
        Use the printed eq. 12 and the cone from ``n_hat``.
    tol : float
        Goal distance below which the command is ill-posed [length].
    predict : bool
        Attach the forward-model outcome.

    Raises
    ------
    IllPosedError
        At the goal, for a degenerate C-edge, or when a chosen cone edge has ``n'.e <= 0``.
    """
    contacts = state.contacts
    pose = state.pose
    p1 = (pose.x, pose.y, state.rho * pose.phi)
    p2t = (float(p2[0]), float(p2[1]), float(p2[2]))
    v_t = desired_velocity_t(contacts, p1, p2t, speed, paper_literal=paper_literal, tol=tol)
    senses = []
    edges = []
    modes = []
    vtn = vec3.norm(v_t)
    for k, geo in enumerate(contacts):
        g = geo.scalars
        npr, vf = g.n_prime, g.v_f
        modes.append(mode_of_slip(vec3.dot(vf, v_t), vtn, vec3.norm(vf)))
        # t_p is a positive multiple of n' x t_r
        sense = -1 if vec3.dot(v_t, vec3.cross(npr, g.t_r)) > 0 else +1
        base = vec3.scale(1.0 / vec3.norm(npr), npr) if paper_literal else npr
        e = vec3.axpy(sense * g.mu, vf, base)
        e = vec3.scale(1.0 / vec3.norm(e), e)
        ne = vec3.dot(npr, e)
        if ne <= 0:
            name = "e_minus" if sense < 0 else "e_plus"
            raise IllPosedError(
                f"contact {k}: the chosen friction-cone edge {name} has n'.e = {ne:.4g} <= 0, so pushing "
                "against it does not press the contact: sliding in this sense is ill-posed (mu too high "
                "for this lever arm)")
        senses.append(sense)
        edges.append(e)
    if len(contacts) == 1:
        v_f = vec3.scale(-push, edges[0])
    else:
        w = vec3.axpy(beta[0], edges[0], vec3.scale(beta[1], edges[1]))
        nw = vec3.norm(w)
        if nw <= 1e-12:
            raise IllPosedError("the weighted cone edges beta_i e_i + beta_j e_j cancel: no contact force direction")
        v_f = vec3.scale(-push / nw, w)
    vecs = np.array(((v_t[0] + v_f[0], v_t[1] + v_f[1], v_t[2] + v_f[2]), v_t, v_f))
    v_c = vecs[0]
    method = "closed-form (paper-literal)" if paper_literal else "closed-form"
    predicted = None
    if predict:
        from .forward import predict as forward_predict

        predicted = forward_predict(state, v_c)
    return Command(method, v_c, vecs[1], vecs[2], tuple(modes), predicted,
                   details={"edges": [_EDGE_NAMES[s] for s in senses], "beta": beta, "push": push, "speed": speed})


_EDGE_NAMES = {-1: "e_minus", 1: "e_plus"}


def closed_form_command(problem: Problem, *, pose: Pose | None = None,
                        contacts: tuple[ContactSpec, ...] | None = None, paper_literal: bool = False,
                        predict: bool = True) -> Command:
    """The closed-form command of Props. 5-8 for ``problem`` at ``pose`` (default: the start).

    ``beta`` comes from the problem's ``[command]`` (default ``(1, 1)``).

    Raises
    ------
    IllPosedError
        See :func:`closed_form_from_state`; also for zero or more than two contacts.
    """
    state = contact_state(problem, pose, contacts)
    if not 1 <= len(state.contacts) <= 2:
        raise IllPosedError(f"{problem.path}: the closed form needs one or two contacts, this situation has "
                            f"{len(state.contacts)}")
    c = problem.command
    return closed_form_from_state(state, problem.p2, c.speed, c.push, c.beta, paper_literal=paper_literal,
                                  tol=problem.tol, predict=predict)
