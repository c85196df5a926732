"""The paper's closed-form command ``v_c = v_t + v_f`` (Props. 5-8), with the errata corrected.

One contact (Prop. 6): ``v_f = -push * e_minus`` if ``v_t . t_p > 0``, else ``-push * e_plus``.
Two contacts (Prop. 8): ``v_f = -push * unit(beta_i e_i + beta_j e_j)`` with each ``e_k`` chosen
the same way. Cone edges are ``unit(n' +- mu v_f)`` from the unnormalized ``n'``;
``paper_literal=True`` reproduces the printed formulas (eq. 12 as printed, cone from ``n_hat``).

**Ties.** ``v_t`` lies in the contact's tangent plane, where ``v_f . v_t = (v_f . t_p)(v_t . t_p)`` and
``v_f . t_p = (rho^2 + n_q^2 + v_q^2) / (rho |n' x t_r|) > 0``: the rule of Prop. 6 is the sign of the
contact point's sliding speed. When the desired motion is a pure rotation about the contact point,
``v_t . t_p`` is zero and only round-off picks an edge (a 1e-12 change of the input would flip the
command). synth calls a contact tied when its sliding speed is below the stick tolerance
(:data:`synth.commands.result.STICK_REL_TOL`, relative to ``|v_t| |v_f|``): the contact is to stick, and the tie
goes to Prop. 6's "otherwise" branch, ``e_plus``, every time (the reaction on the cone's boundary: no
friction reserve, which the QP's aim at the cone's axis ``n'`` provides); the command says so
(``details["tie"]``, ``details["ties"]``). ``paper_literal=True`` keeps the printed test on ``v_t . t_p``
with its round-off.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from synth._types import Array, Vec3
from synth.commands.result import PRESS_TOL, Command
from synth.errors import IllPosedError
from synth.geometry import vec3
from synth.geometry.contact import ContactScalars
from synth.geometry.desired import STICK_REL_TOL, desired_velocity_scalars, mode_of_slip
from synth.geometry.state import ContactState, contact_state
from synth.model.problem import ContactSpec, Pose, Problem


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
    pose = state.pose
    gs = tuple([g.scalars for g in state.contacts])
    p1 = (pose.x, pose.y, state.rho * pose.phi)
    p2t = (float(p2[0]), float(p2[1]), float(p2[2]))
    vecs, modes, details = _closed_form_parts(gs, p1, p2t, speed, push, beta, paper_literal, tol)
    v_c = vecs[0]
    predicted = None
    if predict:
        from synth.forward import predict as forward_predict

        predicted = forward_predict(state, v_c)
    return Command("paper-literal" if paper_literal else "closed-form", v_c, vecs[1], vecs[2], modes, predicted,
                   details=details)


def closed_form_scalars(gs: tuple[ContactScalars, ...], p1: Vec3, p2: Vec3, speed: float, push: float,
                        beta: tuple[float, float] = (1.0, 1.0), *, tol: float = 1e-12) -> Command:
    """:func:`closed_form_from_state` (``paper_literal=False``, ``predict=False``) from the contacts'
    :class:`~synth.geometry.contact.ContactScalars` ``gs`` (one or two) and the configurations ``p1``, ``p2`` as
    plain-float ``(x, y, q)`` [length]: no :class:`ContactState` (the control-rate path of
    :meth:`synth.Controller.command`). The same floats in the same order, so the same command, bit for bit.
    """
    vecs, modes, details = _closed_form_parts(gs, p1, p2, speed, push, beta, False, tol)
    return Command("closed-form", vecs[0], vecs[1], vecs[2], modes, None, details=details)


def _closed_form_parts(gs: tuple[ContactScalars, ...], p1: Vec3, p2: Vec3, speed: float, push: float,
                       beta: tuple[float, float], paper_literal: bool, tol: float) -> tuple[Array, tuple[str, ...],
                                                                                          dict[str, Any]]:
    """The rows ``(v_c, v_t, v_f)`` of an array ``(3, 3)`` [length/s], the desired modes and the details of the
    closed-form command (Props. 5-8) for contacts ``gs`` at ``p1`` toward ``p2``."""
    v_t = desired_velocity_scalars(gs, p1, p2, speed, paper_literal=paper_literal, tol=tol)
    if paper_literal:
        senses, edges, modes, ties = _edges_literal(gs, v_t)
    else:
        senses, edges, modes, ties = _edges(gs, v_t)
    if len(gs) == 1:
        e = edges[0]
        v_f = (-push * e[0], -push * e[1], -push * e[2])
    else:
        (a0, a1, a2), (b0, b1, b2) = edges
        b_0, b_1 = beta[0], beta[1]
        c0, c1, c2 = b_1 * b0, b_1 * b1, b_1 * b2
        w0, w1, w2 = b_0 * a0 + c0, b_0 * a1 + c1, b_0 * a2 + c2  # beta_i e_i + beta_j e_j
        nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if nw <= 1e-12 * (b_0 + b_1):  # relative: |beta_i e_i + beta_j e_j| <= beta_i + beta_j (unit edges)
            raise IllPosedError("the weighted cone edges beta_i e_i + beta_j e_j cancel: no contact force direction")
        s = -push / nw
        v_f = (s * w0, s * w1, s * w2)
    vecs = np.array(((v_t[0] + v_f[0], v_t[1] + v_f[1], v_t[2] + v_f[2]), v_t, v_f))
    return vecs, tuple(modes), {"edges": [_EDGE_NAMES[s] for s in senses], "beta": beta, "push": push,
                                "speed": speed, "tie": bool(ties), "ties": ties}


def _edges_literal(gs: tuple[ContactScalars, ...], v_t: Vec3) -> tuple[list[int], list[Vec3], list[str], list[int]]:
    """Per contact: the sense, the cone edge ``e`` (the printed rule and cone from ``n_hat``), the desired mode; and
    the tied contacts."""
    senses = []
    edges = []
    modes = []
    ties = []
    vtn = vec3.norm(v_t)
    for k, g in enumerate(gs):
        npr, vf = g.n_prime, g.v_f
        mode = mode_of_slip(vec3.dot(vf, v_t), vtn, vec3.norm(vf))
        modes.append(mode)
        nn = vec3.norm(npr)
        # the printed rule: e_minus if v_t . t_p > 0 (t_p a positive multiple of n' x t_r), else e_plus
        sense = -1 if vec3.dot(v_t, vec3.cross(npr, g.t_r)) > 0 else +1
        if mode == "stick":
            ties.append(k)
        base = vec3.scale(1.0 / nn, npr)
        e = vec3.axpy(sense * g.mu, vf, base)
        e = vec3.scale(1.0 / vec3.norm(e), e)
        ne = vec3.dot(npr, e)
        _check_press(k, sense, ne, nn)
        senses.append(sense)
        edges.append(e)
    return senses, edges, modes, ties


def _check_press(k: int, sense: int, ne: float, nn: float) -> None:
    """Raise IllPosedError when contact ``k``'s chosen cone edge does not press it: ``n'.e <= PRESS_TOL |n'|``."""
    if ne <= PRESS_TOL * nn:
        raise IllPosedError(
            f"contact {k}: the chosen friction-cone edge {_EDGE_NAMES[sense]} has n'.e = {ne:.4g} <= 0, so pushing "
            "against it does not press the contact: sliding in this sense is ill-posed (mu too high "
            "for this lever arm)")


def _edges(gs: tuple[ContactScalars, ...], v_t: Vec3) -> tuple[list[int], list[Vec3], list[str], list[int]]:
    """Per contact: the sense of Prop. 6 (the sign of the sliding speed ``v_f . v_t``, a tie to ``e_plus``), the cone
    edge ``e = unit(n' + sense mu v_f)``, the desired mode; and the tied contacts. The loop of
    :func:`_edges_literal` without its paper-literal branches, on plain floats inlined (the control-rate path)."""
    t0, t1, t2 = v_t
    vtn = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    senses, edges, modes, ties = [], [], [], []
    for k, g in enumerate(gs):
        nx, ny, mu, rho = g.nx, g.ny, g.mu, g.rho
        n2, f2 = g.nq / rho, g.vq / rho  # n' = (nx, ny, n2), v_f = (ny, -nx, f2)
        slip = ny * t0 - nx * t1 + f2 * t2
        # v_t lies in the tangent plane, where v_f . v_t = (v_f . t_p)(v_t . t_p) with v_f . t_p > 0: the rule of
        # Prop. 6 is the sign of the sliding speed, and its tie (a pure rotation about the contact point,
        # v_t . t_p = 0 up to round-off) is a sticking contact, given Prop. 6's "otherwise": e_plus
        if abs(slip) <= STICK_REL_TOL * vtn * math.sqrt(nx * nx + ny * ny + f2 * f2):
            mode, sense = "stick", 1
            ties.append(k)
        elif slip > 0:
            mode, sense = "slide+", -1
        else:
            mode, sense = "slide-", 1
        modes.append(mode)
        sm = sense * mu
        e0, e1, e2 = nx + sm * ny, ny - sm * nx, n2 + sm * f2
        ie = 1.0 / math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        e = (e0 * ie, e1 * ie, e2 * ie)
        nn = math.sqrt(nx * nx + ny * ny + n2 * n2)
        ne = nx * e[0] + ny * e[1] + n2 * e[2]
        _check_press(k, sense, ne, nn)
        senses.append(sense)
        edges.append(e)
    return senses, edges, modes, ties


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
                                  tol=problem.tol, predict=predict).at(state.rho, state.pose)
