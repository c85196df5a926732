"""The nominal (single-scenario) command QP, posed in ``y = (v_o, lam)`` and built on plain floats.

The same QP as ``build_command_qp([state], ...)`` (:mod:`synth.commands.qp.build`) through the invertible map
``x = (v_c, lam) = T y``; its objective is diagonal there and each constraint involves ``v_o`` or
``lam`` alone, so a per-modes template (constant entries, index arrays) makes the build a copy and
one indexed assignment. This is the control-rate path of :func:`synth.synthesize`.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from synth._types import Array, WRows
from synth.commands.qp.build import (
    PRESS_TOL,
    Column,
    CommandQP,
    bounds_and_sense,
    check_pair_presses,
    check_presses,
    force_columns,
    target_split,
)
from synth.geometry.desired import SLIDING_SENSE
from synth.geometry.state import ContactState


def build_nominal_qp(state: ContactState, modes: tuple[str, ...], v_t: Array, targets: Array, *, push: float,
                     force_weight: float = 0.1) -> CommandQP:
    """The single-scenario QP of :func:`build_command_qp` (no margins), posed in ``y = (v_o, lam)``.

    With one scenario the predicted motion ``v_o = v_c + W G lam`` (``W = B^-1``, ``G`` the reaction
    columns) is as good a variable as ``v_c``: the map ``x = (v_c, lam) = T y``,
    ``T = [[I, -W G], [0, I]]``, is invertible, so this is the same QP in other coordinates, with the
    same optimum (``tests/test_qp.py``). In them the objective is diagonal,
    ``|v_o - v_t|^2 + sum_j c_j (lam_j - lam*_j)^2``, the constraints involve ``v_o`` or ``lam``
    alone, and ``B`` only enters the command ``v_c = command_map @ y = v_o - W G lam``: a build of a
    few lists at control rate.

    Raises IllPosedError (see :func:`check_presses`) for a sliding contact whose reaction does not
    press it, where the QP would be meaningless (:func:`build_command_qp` leaves that check to its caller).
    """
    return build_nominal_qp_floats(state, modes, (float(v_t[0]), float(v_t[1]), float(v_t[2])), push=push,
                              force_weight=force_weight, targets=targets.tolist())


class NominalParts(NamedTuple):
    """The nominal QP of :func:`build_nominal_qp` as the arrays daqp takes and the lists they came from."""

    P: Array
    q: Array
    C: Array
    bu: Array
    mi: int
    meta: list[tuple[int, str]]
    WG: list[tuple[float, float, float]]
    targets: list[float]
    scale: float
    PCq: Array
    bl: Array
    sense: NDArray[np.intc]


def build_nominal_qp_floats(state: ContactState, modes: tuple[str, ...], vt: tuple[float, float, float], *, push: float,
                       force_weight: float = 0.1, beta: tuple[float, ...] = (1.0, 1.0),
                       targets: list[float] | None = None, W_rows: WRows | None = None) -> CommandQP:
    """:func:`build_nominal_qp` on plain floats: :func:`nominal_parts` as a :class:`CommandQP`."""
    pa = nominal_parts(state, modes, vt, push=push, force_weight=force_weight, beta=beta, targets=targets,
                       W_rows=W_rows)
    n, mi, WG = pa.P.shape[0], pa.mi, pa.WG
    T = np.array([[1.0, 0.0, 0.0] + [-w[0] for w in WG], [0.0, 1.0, 0.0] + [-w[1] for w in WG],
                  [0.0, 0.0, 1.0] + [-w[2] for w in WG]])
    C, bu = pa.C, pa.bu.copy()  # pa.bu is shared between calls (read-only there); the QP's h and b are its own
    qp = CommandQP(pa.P, pa.q, C[:mi], bu[:mi], C[mi:], bu[mi:],
                   [Column(0, k, kind, 3 + j) for j, (k, kind) in enumerate(pa.meta)], [np.eye(3, n)],
                   np.array(pa.targets), command_map=T)
    # daqp's stacked form and the residual scale, from the same lists (see CommandQP.stacked)
    qp.__dict__["stacked"] = (C, bu, pa.bl, pa.sense)
    qp.__dict__["scale"] = pa.scale
    return qp


def nominal_parts(state: ContactState, modes: tuple[str, ...], vt: tuple[float, float, float], *, push: float,
                  force_weight: float = 0.1, beta: tuple[float, ...] = (1.0, 1.0),
                  targets: list[float] | None = None, W_rows: WRows | None = None) -> NominalParts:
    """The nominal QP's arrays on plain floats (the control-rate path), one pass over the contacts.

    Without ``targets`` they are :func:`force_targets` with weights ``beta``. ``W_rows`` replaces
    ``state.W_rows`` (``B^-1``), e.g. by ``B^-1`` in normalized units (:mod:`synth.commands.qp.tracking`).
    Raises IllPosedError (see :func:`check_presses`) for one sliding contact whose reaction does not
    press it, or two whose reactions can never press either (:func:`check_pair_presses`).
    """
    rows = state.W_rows if W_rows is None else W_rows
    (W00, W01, W02), (W10, W11, W12), (W20, W21, W22) = rows
    contacts = state.contacts
    single = len(modes) == 1
    tp = _nominal_template(modes)
    meta = tp.meta
    WG: list[tuple[float, float, float]] = []  # W d per reaction column d
    dn: list[float] = []  # |d| of the normal columns
    ds: list[tuple[float, float, float]] = []
    vals: list[float] = []  # the entries of C that depend on the state, in the template's order
    for k, mo in enumerate(modes):
        g = contacts[k].scalars
        sig = SLIDING_SENSE[mo]
        n0, n1, n2 = g.nx, g.ny, g.nq / g.rho
        f0, f1, f2 = g.ny, -g.nx, g.vq / g.rho
        s = -sig * g.mu
        d = (n0 + s * f0, n1 + s * f1, n2 + s * f2)
        Wd = (W00 * d[0] + W01 * d[1] + W02 * d[2], W10 * d[0] + W11 * d[1] + W12 * d[2],
              W20 * d[0] + W21 * d[1] + W22 * d[2])
        WG.append(Wd)
        ds.append(d)
        dn.append(math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
        if sig != 0:
            if single:
                nWd = n0 * Wd[0] + n1 * Wd[1] + n2 * Wd[2]
                if nWd <= PRESS_TOL * math.sqrt((n0 * n0 + n1 * n1 + n2 * n2)
                                                * (Wd[0] * Wd[0] + Wd[1] * Wd[1] + Wd[2] * Wd[2])):
                    check_presses(k, mo, nWd, math.sqrt((n0 * n0 + n1 * n1 + n2 * n2)
                                                        * (Wd[0] * Wd[0] + Wd[1] * Wd[1] + Wd[2] * Wd[2])))
            vals += (n0, n1, n2, -sig * f0, -sig * f1, -sig * f2)
        else:
            WG.append((W00 * f0 + W01 * f1 + W02 * f2, W10 * f0 + W11 * f1 + W12 * f2, W20 * f0 + W21 * f1 + W22 * f2))
            vals += (n0, n1, n2, f0, f1, f2, -g.mu, -g.mu)
    if len(modes) == 2 and SLIDING_SENSE[modes[0]] != 0 and SLIDING_SENSE[modes[1]] != 0:
        check_pair_presses(contacts, ds, WG)
    if targets is None:
        tg = target_split(ds, dn, rows, push, beta if len(modes) == 2 else (1.0,) * len(modes), meta)
    else:
        tg = targets
    tmax = max(max(tg), -min(tg))
    ws = 2.0 * push * push * force_weight
    pd = [2.0, 2.0, 2.0]  # P's diagonal: 2 for v_o, 2 c_j for lam_j
    ql = [-2.0 * vt[0], -2.0 * vt[1], -2.0 * vt[2]]  # q: -2 v_t, -2 c_j lam*_j
    for t in tg:
        c2 = ws / (t * t) if t != 0 else ws / (tmax * tmax)
        pd.append(c2)
        ql.append(-c2 * t)
    n, mi = tp.n, tp.mi
    buf = tp.buffer.copy()  # [P; C; q] in one array: P, C and q are contiguous views of it
    buf.ravel()[tp.flat] = pd + vals + ql
    return NominalParts(buf[:n], buf[-1], buf[n:-1], tp.bu, mi, meta, WG, tg, max(max(ql), -min(ql)), buf, tp.bl,
                        tp.sense)


class _NominalTemplate(NamedTuple):
    """What the nominal QP's arrays share for one tuple of modes: the columns, ``[P; C; q]`` with the
    constant entries of ``C`` (``-1`` on ``lam_n``, ``+-1`` on ``lam_t``), and where ``P``'s diagonal, the
    state's entries of ``C`` and ``q`` go (flat indices, in that order)."""

    meta: list[tuple[int, str]]
    n: int
    mi: int
    buffer: Array
    flat: NDArray[np.intp]
    bu: Array
    bl: Array
    sense: NDArray[np.intc]


@functools.lru_cache(maxsize=64)
def _nominal_template(modes: tuple[str, ...]) -> _NominalTemplate:
    """Rows of ``C``: per contact, ``-lam_n <= 0`` then ``-sigma v_f . v_o <= 0`` (sliding) or
    ``+-lam_t - mu lam_n <= 0`` (sticking), for every contact; then ``n' . v_o = 0`` and ``v_f . v_o = 0``
    (sticking). The state's entries are listed per contact as ``n'``, then ``-sigma v_f`` (sliding) or
    ``v_f, -mu, -mu`` (sticking), matching :func:`nominal_parts`."""
    meta = force_columns(modes)
    n = 3 + len(meta)
    mi = sum(2 if SLIDING_SENSE[mo] != 0 else 3 for mo in modes)
    me = sum(1 if SLIDING_SENSE[mo] != 0 else 2 for mo in modes)
    buffer = np.zeros((n + mi + me + 1, n))  # [P; C; q]
    C = buffer[n:-1]
    var: list[int] = []
    g_row, a_row, j = 0, mi, 0
    for mo in modes:
        C[g_row, 3 + j] = -1.0
        var += [a_row * n, a_row * n + 1, a_row * n + 2]  # n'
        if SLIDING_SENSE[mo] != 0:
            var += [(g_row + 1) * n, (g_row + 1) * n + 1, (g_row + 1) * n + 2]  # -sigma v_f
            g_row, a_row, j = g_row + 2, a_row + 1, j + 1
        else:
            var += [(a_row + 1) * n, (a_row + 1) * n + 1, (a_row + 1) * n + 2]  # v_f
            C[g_row + 1, 4 + j], C[g_row + 2, 4 + j] = 1.0, -1.0
            var += [(g_row + 1) * n + 3 + j, (g_row + 2) * n + 3 + j]  # -mu on lam_n
            g_row, a_row, j = g_row + 3, a_row + 2, j + 2
    flat = np.concatenate((np.arange(n) * (n + 1), n * n + np.array(var, dtype=np.intp),
                           (n + mi + me) * n + np.arange(n)))
    return _NominalTemplate(meta, n, mi, buffer, flat, np.zeros(mi + me), *bounds_and_sense(mi, me))
