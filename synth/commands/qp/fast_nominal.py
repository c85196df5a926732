"""The nominal command QP from the contacts' plain floats: the control-rate path of :class:`synth.Controller`.

:func:`nominal_command_scalars` is :func:`synth.commands.qp.tracking.synthesize_from_state` for the nominal QP
(no uncertainty, ``solver=None``) without a :class:`~synth.geometry.state.ContactState`: the desired motion and
modes (Props. 5 and 7) from :class:`~synth.geometry.contact.ContactScalars`, the QP solved at its certified KKT point
(:func:`synth.commands.qp.kkt_point.kkt_point`), the command assembled as
:func:`synth.commands.qp.tracking._nominal_command` assembles it (:func:`assemble`), and for two contacts the same
ambiguity check (the forward outcome in the normalized units of :func:`synth.commands.qp.tracking._units`, by
:func:`synth.forward.fast.predict_status_floats`) and the same rescaling. It returns None wherever that path would do
something else (the KKT point not certified: daqp; an ambiguous or undecided outcome: the margin QP or the
reference), and the caller then runs that path.

All in normalized units: velocities by ``v = max(speed, push)``, forces by ``b v`` with ``b = max(diag B)``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

import synth.forward as _forward
from synth._types import Vec3, WRows
from synth.commands.qp.kkt_point import kkt_point
from synth.commands.result import Command
from synth.forward.fast import predict_status_floats
from synth.geometry.contact import ContactScalars
from synth.geometry.desired import desired_modes_scalars, desired_velocity_scalars


class NominalUnits(NamedTuple):
    """The units of one nominal QP: damping ``b = max(diag B)``, velocity ``v = max(speed, push)`` and ``B^-1 b``
    (``W_rows``, three rows of plain floats), for the ``speed`` and ``push`` [length/s] it is posed with."""

    b: float
    v: float
    W_rows: WRows
    speed: float
    push: float


def nominal_units(B: Any, W: Any, speed: float, push: float) -> NominalUnits:
    """:class:`NominalUnits` of damping ``B`` with inverse ``W`` (arrays ``(3, 3)``), as
    :func:`synth.commands.qp.tracking._units` and :func:`~synth.commands.qp.tracking._nominal_command` compute them."""
    b = max(float(B[0, 0]), float(B[1, 1]), float(B[2, 2]))
    rows = tuple(tuple(r) for r in W.tolist())
    return NominalUnits(b, max(speed, push), tuple((r[0] * b, r[1] * b, r[2] * b) for r in rows),  # type: ignore
                        speed, push)


class TwoContactUnits(NamedTuple):
    """What the two-contact nominal QP of :func:`synth.commands.qp.tracking.synthesize_from_state` is posed in: the
    outer units ``(b, v)`` of the problem, the inner :class:`NominalUnits` of the state with its damping scaled by
    ``1 / b`` (``B_rows``: that damping as three rows, for the ambiguity check)."""

    b: float
    v: float
    inner: NominalUnits
    B_rows: list[list[float]]


def two_contact_units(B: Any, W: Any, speed: float, push: float) -> TwoContactUnits:
    """:class:`TwoContactUnits` of damping ``B`` with inverse ``W``, as
    :meth:`~synth.geometry.state.ContactState.with_damping_scaled` and the nominal path compute them."""
    b = max(float(B[0, 0]), float(B[1, 1]), float(B[2, 2]))
    v = max(speed, push)
    factor = 1.0 / b
    Bn, Wn = B * factor, W / factor
    return TwoContactUnits(b, v, nominal_units(Bn, Wn, speed / v, push / v), Bn.tolist())


def assemble(xl: list[float], WG: list[Vec3], targets: list[float], v_tt: Vec3, modes: tuple[str, ...], b: float,
             v: float, outer: tuple[float, float] | None = None) -> tuple[Any, dict[str, Any]]:
    """The rows ``(v_c, v_t, v_f)`` (array ``(3, 3)``, [length/s]) and the details of the nominal command from the
    QP's solution ``xl = (v_o, lam)`` in normalized units: ``v_c = (v_o - sum_j WG_j lam_j) v``, forces times
    ``b v``. ``outer = (v', b')``: the command of a QP posed in units already normalized by ``v'`` and ``b' v'``,
    brought back to the problem's units as :func:`synth.commands.qp.tracking._rescaled` brings it (each velocity
    times ``v'`` and each force times ``b' v'`` after the first conversion, in that order)."""
    v0, v1, v2 = xl[0], xl[1], xl[2]
    for j in range(len(WG)):
        w = WG[j]
        lj = xl[3 + j]
        v0 -= w[0] * lj
        v1 -= w[1] * lj
        v2 -= w[2] * lj
    v0, v1, v2 = v0 * v, v1 * v, v2 * v
    f = b * v
    K = len(modes)
    if outer is None:
        vecs = np.array(((v0, v1, v2), v_tt, (v0 - v_tt[0], v1 - v_tt[1], v2 - v_tt[2])))
        return vecs, {"scenarios": 1, "targets": [t * f for t in targets], "f_min": [0.0] * K, "s_min": [0.0] * K,
                      "robust": False, "normal_force_margin": None, "lam": [[x * f for x in xl[3:]]]}
    vo, bo = outer
    fo = bo * vo
    t0, t1, t2 = v_tt
    vecs = np.array(((v0 * vo, v1 * vo, v2 * vo), (t0 * vo, t1 * vo, t2 * vo),
                     ((v0 - t0) * vo, (v1 - t1) * vo, (v2 - t2) * vo)))
    z = 0.0 * fo
    return vecs, {"scenarios": 1, "targets": [t * f * fo for t in targets], "f_min": [z] * K,
                  "s_min": [0.0 * vo] * K, "robust": False, "normal_force_margin": None,
                  "lam": [[x * f * fo for x in xl[3:]]]}


def _solve(gs: tuple[ContactScalars, ...], p1: Vec3, p2: Vec3, beta: tuple[float, ...], units: NominalUnits,
           force_weight: float, tol: float) -> tuple[Any, Vec3, tuple[str, ...]] | None:
    """The desired motion and modes and the certified KKT point ``(y, WG, targets, info)`` of the nominal QP, or
    None."""
    v_tt = desired_velocity_scalars(gs, p1, p2, units.speed, tol=tol)
    modes = desired_modes_scalars(gs, v_tt)
    iv = 1.0 / units.v
    got = kkt_point(gs, modes, (v_tt[0] * iv, v_tt[1] * iv, v_tt[2] * iv), push=units.push * iv,
                    force_weight=force_weight, beta=beta, W_rows=units.W_rows)
    if got is None:
        return None
    return got, v_tt, modes


def nominal_command_scalars(gs: tuple[ContactScalars, ...], p1: Vec3, p2: Vec3, beta: tuple[float, ...],
                            units: NominalUnits, *, force_weight: float = 0.1, tol: float = 1e-12) -> Command | None:
    """The one-contact nominal QP command (or a two-contact one without its ambiguity check) for contacts ``gs`` at
    ``p1`` toward ``p2`` (plain-float ``(x, y, q)`` [length]) with ``units.speed``, ``units.push``; None when its KKT
    point is not certified (the caller then solves with daqp).

    Raises
    ------
    IllPosedError
        As :func:`synth.commands.qp.tracking.synthesize_from_state` (at the goal, a contact not pressed, ...).
    """
    got = _solve(gs, p1, p2, beta, units, force_weight, tol)
    if got is None:
        return None
    (xl, WG, targets, info), v_tt, modes = got
    vecs, details = assemble(xl, WG, targets, v_tt, modes, units.b, units.v)
    return Command("qp", vecs[0], vecs[1], vecs[2], modes, None, info, details)


def two_contact_command_scalars(gs: tuple[ContactScalars, ...], p1: Vec3, p2: Vec3, beta: tuple[float, ...],
                                units: TwoContactUnits, *, force_weight: float = 0.1,
                                tol: float = 1e-12) -> Command | None:
    """The two-contact nominal QP command of :func:`synth.commands.qp.tracking.synthesize_from_state`
    (``maximize_margin=None``): the nominal command in the inner units, kept when its forward outcome there is not
    ambiguous, in the problem's units. None when the KKT point is not certified, the outcome is ambiguous (the
    caller then looks for a command with a unique outcome, the margin QP) or the fast forward path cannot decide it
    (the caller then runs the reference)."""
    if _forward.DEFAULT_METHOD != "auto":  # SYNTH_FORWARD asks for the reference: the state path runs it
        return None
    inner = units.inner
    got = _solve(gs, p1, p2, beta, inner, force_weight, tol)
    if got is None:
        return None
    (xl, WG, targets, info), v_tt, modes = got
    v, v0, v1, v2 = inner.v, xl[0], xl[1], xl[2]
    for j in range(len(WG)):  # v_c in the inner units, as assemble computes it
        w = WG[j]
        lj = xl[3 + j]
        v0 -= w[0] * lj
        v1 -= w[1] * lj
        v2 -= w[2] * lj
    a, c = gs
    cs = [(a.nx, a.ny, a.nq / a.rho, a.ny, -a.nx, a.vq / a.rho, a.mu),
          (c.nx, c.ny, c.nq / c.rho, c.ny, -c.nx, c.vq / c.rho, c.mu)]
    status = predict_status_floats(units.B_rows, cs, (v0 * v, v1 * v, v2 * v))
    if status is None or status == "ambiguous":
        return None
    vecs, details = assemble(xl, WG, targets, v_tt, modes, inner.b, v, (units.v, units.b))
    return Command("qp", vecs[0], vecs[1], vecs[2], modes, None, info, details)
