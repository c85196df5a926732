r"""What the sign conditions of three and four contacts imply: the index tables and margins of the pruned enumeration.

For ``K >= 3`` contacts the reference :class:`~synth.forward.reference.ForwardModel` prepares all ``4**K`` mode
assignments (64 or 256): every *singular* one (more than three velocity constraints, 22 of 64 and 163 of 256) by an
SVD of its own, and the jammed outcome's force family by a vertex enumeration over every subset of its constraints.
:class:`~synth.forward.direct.DirectModel` decides the same prediction from far fewer assignments:

* the regular ones (at most three velocity constraints), prepared as the reference prepares them;
* of the singular ones only the first (it places the zero-velocity group in the output order) and the all-stick one
  (its force family), when the velocity rows of every singular assignment decisively span ``R^3`` (then they all
  have ``v_o = 0``, and the others would change nothing);
* the force family at ``v_o = 0`` from its vertices (the regular assignments with three force unknowns and zero
  velocity) and its rays (the null vectors of the assignments with four force unknowns).

This module holds the tables of that selection (they depend on ``K`` only) and the margins of its decisions; a case
that cannot be decided with them raises :class:`_Doubt` and the reference decides it.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np

from synth.forward.assignments import _tables
from synth.forward.results import STICK

#: Relative margin of every decision the pruning makes (far above the reference's 1e-9 / 1e-10 tolerances).
DOUBT = 1e-7
#: The third singular value of a singular assignment's system must exceed this many times the reference's rank
#: threshold ``tol |Wh|_1``.
RANK_MARGIN = 1e3


class _Doubt(Exception):
    """The pruned model cannot decide this case exactly as the reference would."""


@cache
def _pruning_tables(K: int) -> tuple[Any, ...]:
    """Index tables of the pruning (depend on ``K`` only): the prepared assignments (the regular ones, the first
    singular one and the all-stick one, in order) with their rows of the reference's tables, which of them have
    three force unknowns, and for those with four their velocity rows and ``lam = (E1 + E2 diag(0, mu)) u`` in
    their four unknowns ``u``."""
    codes, used, colidx, size, sgn, pair, t_reg, t_sing, _ = _tables(K)
    D = 2 * K
    reg = np.flatnonzero(size <= 3)
    sing = np.flatnonzero(size > 3)
    first = int(sing[0])
    allstick = int(np.flatnonzero(np.all(codes == STICK, axis=1))[0])
    sel = np.sort(np.concatenate([reg, [first, allstick]]))
    is_reg = size[sel] <= 3
    tests = np.where(is_reg[:, None], t_reg[sel], t_sing[sel])[:, :, None].astype(float)
    pos3 = np.flatnonzero(size[sel] == 3)
    four = np.flatnonzero(size == 4)
    rows4 = np.array([np.flatnonzero(used[i]) for i in four.tolist()], dtype=np.intp).reshape(four.size, 4)
    E1 = np.zeros((four.size, D, 4))
    E2 = np.zeros((four.size, D, 4))
    for a, code in enumerate(codes[four].tolist()):
        j = 0
        for k, ck in enumerate(code):
            if ck == STICK:
                E1[a, k, j], E1[a, K + k, j + 1] = 1.0, 1.0
                j += 2
            elif ck != 0:
                E1[a, k, j], E2[a, K + k, j] = 1.0, (-1.0 if ck == 2 else 1.0)
                j += 1
    arrays = (sel, is_reg, codes[sel], used[sel], colidx[sel], sgn[sel], pair[sel], tests, pos3, rows4, E1, E2)
    for x in arrays:
        x.setflags(write=False)
    return (*arrays, [tuple(r) for r in codes[sel].tolist()], sel.tolist().index(allstick))
