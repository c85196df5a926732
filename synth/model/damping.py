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
    if not np.allclose(B, B.T, rtol=0, atol=1e-12 * float(np.max(np.abs(B)))):
        return "is not symmetric"
    try:
        np.linalg.cholesky(B)
    except np.linalg.LinAlgError:
        return f"is not positive definite (eigenvalues {np.round(np.linalg.eigvalsh(B), 6).tolist()})"
    return None


def is_spd(B: Array) -> bool:
    """Whether ``B`` is symmetric positive definite (:func:`damping_defect` finds nothing)."""
    return damping_defect(B) is None


def damping_condition(B: Array) -> float:
    """``lambda_max(B) / lambda_min(B)`` of a symmetric positive definite ``B``."""
    ev = np.linalg.eigvalsh(np.asarray(B, dtype=float))
    return float(ev[-1] / ev[0])
