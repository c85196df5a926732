"""Huge and tiny commands, and overflow: exact power-of-two prescaling and the finiteness checks of a prediction.

The forward model is linear in the command, so a command with ``max |v_c|`` outside ``[2^-500, 2^500]`` is
predicted scaled by a power of two and scaled back exactly (:func:`_scaled`); a velocity or force that is not
representable raises :class:`_Overflow`, which :meth:`synth.forward.reference.ForwardModel.predict` reports as an
:class:`~synth.errors.InputError` naming the quantity (never NaN or zeros).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from synth._types import Array
from synth.forward.results import Prediction

#: Commands with ``max |v_c|`` outside ``[_PRESCALE_MIN, _PRESCALE_MAX]`` are predicted scaled by
#: a power of two (:meth:`ForwardModel.predict`): their squares would leave the normal floats.
_PRESCALE_MIN, _PRESCALE_MAX = 2.0**-500, 2.0**500


#: Below ``max |v_c| max(diag B) = _GUARD`` no velocity or force can overflow (in the scaled
#: units of the mode systems every value is far below ``1e100``), so numpy's overflow warnings
#: need not be silenced (:meth:`ForwardModel.predict`); the results are checked in any case.
_GUARD = 1e200


_POINT_FIELDS = ("v_o", "lam_n", "lam_t", "reaction", "normal_speed", "sliding_speed")


_RANGE_FIELDS = ("lam_n_range", "lam_t_range", "v_o_range")


_FIELD_NAMES = {"v_o": "velocity v_o", "lam_n": "normal force lam_n", "lam_t": "tangential force lam_t",
                "reaction": "reaction", "normal_speed": "normal speed n'.v_o", "sliding_speed": "sliding speed v_f.v_o",
                "lam_n_range": "range of lam_n", "lam_t_range": "range of lam_t", "v_o_range": "range of v_o"}


class _Overflow(Exception):
    """A velocity or force of a prediction is beyond the floats; ``args[0]`` says which."""


_FLOAT_MAX = float(np.finfo(float).max)


def _largest_finite(lo: Array, hi: Array) -> float:
    """``max |x|`` over the finite entries of ``lo`` and ``hi`` (0 if none)."""
    return max([abs(x) for x in lo.tolist() + hi.tolist() if -math.inf < x < math.inf], default=0.0)


def _checked(pred: Prediction) -> Prediction:
    """``pred``, after checking that every velocity and force is finite (else :class:`_Overflow`).

    Infinite range ends are checked where they are formed (:meth:`ForwardModel._solution`). The
    residual ``|B (v_c - v_o) + N lam_n + F lam_t|`` (``B`` positive definite, ``hypot``) is finite
    only when ``v_o``, the forces and the reaction are; the speeds are checked one by one.
    """
    isfinite = math.isfinite
    for sol in pred.solutions:
        if not (isfinite(sol.residual) and all(map(isfinite, sol.normal_speed.tolist()))
                and all(map(isfinite, sol.sliding_speed.tolist()))):
            bad = [f for f in _POINT_FIELDS if not np.isfinite(getattr(sol, f)).all()]
            raise _Overflow(_FIELD_NAMES[bad[0]] if bad else "balance residual")
    return pred


def _scaled(pred: Prediction, e: int) -> Prediction:
    """``pred`` with every velocity and force times ``2^e`` (exact); :class:`_Overflow` if one is not finite.

    A range end may be infinite (an unbounded family) only where it is infinite in ``pred``.
    """
    out = []
    for sol in pred.solutions:
        vals: dict[str, Any] = {}
        for name in _POINT_FIELDS + _RANGE_FIELDS:
            a = getattr(sol, name)
            if a is None:
                vals[name] = None
                continue
            b = np.ldexp(a, e)
            if not np.array_equal(np.isfinite(b), np.isfinite(a) if name in _RANGE_FIELDS else np.ones(a.shape, bool)):
                raise _Overflow(_FIELD_NAMES[name])
            vals[name] = b
        res = float(np.ldexp(sol.residual, e))
        if not math.isfinite(res):
            raise _Overflow("balance residual")
        out.append(replace(sol, residual=res, **vals))
    return Prediction(pred.status, tuple(out))
