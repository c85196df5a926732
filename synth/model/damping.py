"""The damping matrix ``B`` of the generalized damping controller ``f = B (v_c - v_o)`` (eq. 5): one check for every
path that takes one (problem files, the forward model), and its conditioning.

``B`` is 3x3 in generalized coordinates ``(x, y, q = rho phi)``, symmetric (to ``1e-12`` of its largest entry: the
unit of force is arbitrary) and positive definite (Cholesky).
"""

from __future__ import annotations

import numpy as np

from synth._types import Array

#: Largest condition number ``lambda_max(B) / lambda_min(B)`` accepted for the damping matrix: beyond it
#: ``B^-1`` has fewer than 8 correct digits in double precision.
MAX_DAMPING_CONDITION = 1e8


def damping_defect(B: Array) -> str | None:
    """Why ``B`` is not a damping matrix (``"is not a finite 3x3 array"``, ``"is not symmetric"``, ``"is not positive
    definite (eigenvalues [...])"``), or None when it is one."""
    B = np.asarray(B, dtype=float)
    if B.shape != (3, 3) or not np.all(np.isfinite(B)):
        return "is not a finite 3x3 array"
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = B.tolist()  # plain floats: a few us, it runs per state
    big = max(abs(b00), abs(b01), abs(b02), abs(b10), abs(b11), abs(b12), abs(b20), abs(b21), abs(b22))
    if max(abs(b01 - b10), abs(b02 - b20), abs(b12 - b21)) > 1e-12 * big:
        return "is not symmetric"
    # Cholesky of the symmetric part, in floats: positive definite iff every pivot is positive
    d0 = b00
    if d0 > 0:
        l10, l20 = b01 / d0, b02 / d0
        d1 = b11 - l10 * b01
        if d1 > 0:
            d2 = b22 - l20 * b02 - (b12 - l10 * b02) ** 2 / d1
            if d2 > 0:
                return None
    return f"is not positive definite (eigenvalues {np.round(np.linalg.eigvalsh(B), 6).tolist()})"


def is_spd(B: Array) -> bool:
    """Whether ``B`` is symmetric positive definite (:func:`damping_defect` finds nothing)."""
    return damping_defect(B) is None


def damping_condition(B: Array) -> float:
    """``lambda_max(B) / lambda_min(B)`` of a symmetric positive definite ``B``."""
    ev = np.linalg.eigvalsh(np.asarray(B, dtype=float))
    return float(ev[-1] / ev[0])
