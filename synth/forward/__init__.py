r"""The exact forward model ("the referee"): every quasi-static motion of a damping-controlled object.

Given the contact state at one configuration (active basic contacts ``k = 0..K-1`` with the
generalized normal ``n'_k`` and friction vector ``v_f_k``, friction coefficients ``mu_k``, and
the damping matrix ``B``, symmetric positive definite, all in generalized coordinates
``(x, y, q = rho phi)``) and a commanded velocity ``v_c``, :func:`predict` finds **every**
``(v_o, lam_n, lam_t)`` with the quasi-static balance (eq. 5, ``conventions.md``)

.. math::

    B (v_c - v_o) + \sum_k (\lambda_{n,k} n'_k + \lambda_{t,k} v_{f,k}) = 0

and, at every contact, exactly one of (exact Coulomb friction, velocity-level contact):

==========  ======================================================================
separate    ``lam_n = lam_t = 0``, ``n'.v_o >= 0``
stick       ``n'.v_o = 0``, ``v_f.v_o = 0``, ``lam_n >= 0``, ``|lam_t| <= mu lam_n``
slide+      ``n'.v_o = 0``, ``v_f.v_o > 0``, ``lam_t = -mu lam_n``, ``lam_n >= 0``
slide-      ``n'.v_o = 0``, ``v_f.v_o < 0``, ``lam_t = +mu lam_n``, ``lam_n >= 0``
==========  ======================================================================

``lam_n`` is the normal contact force [force], ``lam_t`` the tangential one along
``t = (n_y, -n_x)`` [force]; ``lam_n n' + lam_t v_f`` is their generalized force
``(F_x, F_y, tau / rho)``. ``n'.v_o`` is the normal speed and ``v_f.v_o`` the sliding speed of the
mobile object's material point at the contact [length/s].

Method
------
All ``4**K`` mode assignments are enumerated. In each, the equalities are linear; eliminating
``v_o = v_c + B^-1 G lam`` leaves a square system ``M z = -A v_c`` in the free force variables
``z`` (``A`` stacks the velocity constraints ``n'_k`` / ``v_f_k``, ``G P`` the force columns), which
is inverted once per contact state (:class:`ForwardModel`), so that a prediction is one small
matrix product and vectorized sign checks. Singular systems are handled exactly:

* *forces statically indeterminate* (``v_o`` unique, e.g. two sticking contacts): the velocity
  is checked, and the set of contact forces compatible with Coulomb's law at that velocity is
  computed (an interval, or a small polytope ranged exactly by vertex enumeration,
  :mod:`synth.forward.polytope`); a representative and the force ranges are returned and the solution
  is marked ``indeterminate``;
* *velocity not unique* (e.g. ``n'^T B^-1 e = 0`` for a sliding contact): the solution family is
  a polytope; its velocity and force ranges are returned (``v_o_range``).

Whether a system is singular is judged at ``tol``: on the singular values of ``M``, except for
assignments of separating and sticking contacts only, whose ``M = A B^-1 A^T`` squares the rows'
singular values (two contact points ``e`` apart would show as ``e^2``): those are judged on the rows
``A`` themselves, so that a wedge of contacts ``1e-7`` apart (forces ``~ |B v_c| / e``) is found.

Solutions are then grouped by velocity (a solution on the boundary between modes is found by
several assignments; it is reported once), and every contact's label is derived from the values:
``lam_n ~ 0`` -> ``separate``; otherwise ``v_f.v_o ~ 0`` -> ``stick``; otherwise ``slide+`` /
``slide-`` by the sign of the sliding speed. Comparisons are made on the problem scaled to
``|v_c| = 1`` and ``max(diag B) = 1`` with the relative tolerance ``tol``.
"""

from __future__ import annotations

import os
from typing import Any

from synth.errors import InputError
from synth.forward.direct import predict_direct
from synth.forward.fast import predict_fast
from synth.forward.reference import ForwardModel, forward_model
from synth.forward.results import MAX_CONTACTS, MODES, Prediction, Solution
from synth.geometry.state import ContactState

__all__ = ["DEFAULT_METHOD", "MAX_CONTACTS", "METHODS", "MODES", "ForwardModel", "Prediction", "Solution",
           "forward_model", "predict"]

# --------------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------------












# --------------------------------------------------------------------------------------------
# Public entry point with a one-state cache
# --------------------------------------------------------------------------------------------





#: Implementation :func:`predict` uses when ``method`` is not given: ``"auto"`` (the fast path of
#: :mod:`synth.forward.fast` for ``K <= 2`` contacts, falling back to the reference
#: :class:`ForwardModel` for degenerate or borderline cases) or ``"reference"`` (always the
#: :class:`ForwardModel`). Set from the environment variable ``SYNTH_FORWARD`` at import.
DEFAULT_METHOD: str = os.environ.get("SYNTH_FORWARD", "auto")

METHODS: tuple[str, ...] = ("auto", "reference")



def predict(state: ContactState, v_c: Any, *, tol: float = 1e-9, method: str | None = None) -> Prediction:
    """Every quasi-static motion of the object under damping control for command ``v_c``.

    Solves ``B (v_c - v_o) + sum_k (lam_n_k n'_k + lam_t_k v_f_k) = 0`` with exact Coulomb friction
    at every contact (separate / stick / slide+ / slide-, see the module docstring) by enumerating
    the ``4**K`` mode assignments.

    Parameters
    ----------
    state : ContactState
        Active contacts (``0 <= K <= 4``) with ``n'``, ``v_f``, ``mu``, and the damping ``B`` (3x3 SPD).
    v_c : array_like (3,)
        Commanded velocity ``(v_x, v_y, v_q)`` in generalized coordinates [length/s].
    tol : float
        Relative tolerance (default ``1e-9``) of the sign and equality tests, applied to the
        problem scaled to ``|v_c| = 1`` and ``max(diag B) = 1``.
    method : {"auto", "reference"}, optional
        ``"auto"``: for ``K <= 2`` contacts, :func:`synth.forward.fast.predict_fast` (plain-float
        enumeration for one command, no per-state preparation; the same result), for three and
        four :func:`synth.forward.direct.predict_direct` (the reference's enumeration without the
        assignments that cannot change the result, solved for this command), each handing
        degenerate and borderline cases to the reference; ``"reference"``: always the prepared
        :class:`ForwardModel` (cached for the last state). Default :data:`DEFAULT_METHOD`
        (``"auto"``, or the environment variable ``SYNTH_FORWARD``).

    Returns
    -------
    Prediction
        ``status`` ``"unique"``, ``"ambiguous"`` or ``"none"`` and the distinct solutions.

    Raises
    ------
    InputError
        ``v_c`` is not three finite numbers, ``tol`` is not in ``(0, 1)``, the state is
        invalid (more than four contacts, damping not SPD, non-finite data), or ``method`` is
        not one of :data:`METHODS`.

    Examples
    --------
    >>> from synth import load_problem
    >>> from synth.geometry.state import contact_state
    >>> st = contact_state(load_problem("problems/box-on-table.toml"))  # doctest: +SKIP
    >>> predict(st, [1.0, -0.5, 0.0]).status  # doctest: +SKIP
    'unique'
    """
    m = DEFAULT_METHOD if method is None else method
    if m == "auto":
        K = len(state.contacts)
        if K <= 2:
            pred = predict_fast(state, v_c, tol=tol)
            if pred is not None:
                return pred
        elif K <= 4:
            pred = predict_direct(state, v_c, tol=tol)
            if pred is not None:
                return pred
    elif m != "reference":
        src = "method" if method is not None else "SYNTH_FORWARD"
        raise InputError(f"{src} must be one of {', '.join(METHODS)}, got {m!r}")
    return forward_model(state, tol=tol).predict(v_c)
