"""The force-split search: two sliding contacts whose QP command cannot be made unique.

Every command ``v_c = v_t - B^-1 (l_1 d_1 + l_2 d_2)`` with ``l_k >= 0``, where ``d_k = n'_k - sigma_k mu_k v_f,k``
is contact ``k``'s reaction direction in its desired sliding sense ``sigma_k`` (generalized units, shape (3,)),
has the desired motion ``v_o = v_t`` as a solution of the forward model: the damping force
``B (v_c - v_t) = -(l_1 d_1 + l_2 d_2)`` is balanced by the two reactions ``l_k d_k`` on their cone edges. Whether
that solution is the *only* one depends on the split ``(l_1, l_2)``: a small push lets one contact separate, a
lopsided one lets the other stick. The QP's cutting planes exclude jams (a facet of the jammed cone); the
alternatives in which one contact separates or sticks are not convex in ``v_c``, so when the QP cannot exclude
them this module scans the split on a polar grid, ``(l_1, l_2) = m (cos a, sin a)``, and keeps the unique one of
least push ``m`` (then nearest to an even split). It is the fallback of the two-contact nominal QP; its
answer is checked by the forward model like every other command.
"""

from __future__ import annotations

import numpy as np

from synth._types import Array
from synth.forward import predict
from synth.geometry.desired import SLIDING_SENSE
from synth.geometry.state import ContactState

#: The split's angles: 48 on (0, pi/2), both ends excluded (a zero share lets that contact separate).
ANGLES = np.linspace(0.01, np.pi / 2 - 0.01, 48)
#: The split's magnitudes, in units of the push budget.
MAGNITUDES = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
_ORDER = ANGLES[np.argsort(np.abs(ANGLES - np.pi / 4), kind="stable")]


def unique_force_split(state: ContactState, v_t: Array, modes: tuple[str, ...], push: float) -> Array | None:
    """The command ``v_c = v_t - B^-1 m (cos a d_1 + sin a d_2)`` (shape (3,), the state's units) of least
    magnitude ``m`` (in ``push * MAGNITUDES``) whose forward outcome is unique and in ``modes``, among the angles
    ``ANGLES`` (rad) nearest to an even split first; ``None`` when no point of
    the grid has a unique desired outcome, or when the modes are not two sliding ones."""
    if len(modes) != 2 or any(SLIDING_SENSE[m] == 0 for m in modes):
        return None
    ds = [g.n_prime - SLIDING_SENSE[m] * g.mu * g.v_f for g, m in zip(state.contacts, modes, strict=True)]
    W = np.linalg.inv(state.damping)
    Wd0, Wd1 = W @ ds[0], W @ ds[1]
    for mag in MAGNITUDES:
        m = mag * push
        for a in _ORDER:
            v_c = v_t - m * (np.cos(a) * Wd0 + np.sin(a) * Wd1)
            pred = predict(state, v_c)
            if pred.status == "unique" and tuple(pred.solutions[0].modes) == tuple(modes):
                return np.asarray(v_c, dtype=float)
    return None
