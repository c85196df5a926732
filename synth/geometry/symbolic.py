"""Symbolic gap functions of the basic contacts (CasADi) and the curvature of C-faces and C-edges.

The gap of a basic contact is written directly from the rigid-body geometry, as a CasADi
expression of the generalized coordinates ``p = (x, y, q)`` with ``phi = q / rho``:

* type B (mobile vertex ``v`` in {T} against the fixed edge ``a -> b`` in {W}, outward normal
  ``n``): the signed distance of the moved vertex from the edge's line,
  ``g(p) = n . ((x, y) + R(phi) v - a)``;
* type A (mobile edge ``u0 -> u1`` in {T} against the fixed vertex ``m`` in {W}): the signed
  distance of ``m`` from the moved edge's line, measured along the moved edge's outward normal
  ``n_T(phi)`` (the unit ``(d_y, -d_x) / |d|`` of the moved edge direction ``d``),
  ``g(p) = n_T(phi) . (m - (x, y) - R(phi) u0)``.

Both are the ``g = n(phi) . (x, y) - D(phi)`` of eqs. 1-3 (zero on the C-face, positive when the
objects are separated), but nothing here uses the closed forms of :mod:`synth.geometry.contact`; the
derivatives come from CasADi's algorithmic differentiation, so they are an independent check of
``n'`` (eq. 6) and give the second-order shape of C-faces and C-edges.

CasADi is imported inside the functions: ``import synth`` does not import it.

All generalized vectors are shape ``(3,)`` in ``(x, y, q)`` [length]; Hessians ``(3, 3)``
[1/length]; curvatures [1/length].
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from synth._types import Array
from synth.errors import IllPosedError
from synth.model.kinds import KINDS
from synth.model.problem import ContactSpec, Problem

if TYPE_CHECKING:  # pragma: no cover
    import casadi



def _gap_expression(problem: Problem, spec: ContactSpec, X: Any) -> Any:
    """The gap of ``spec`` as a CasADi SX expression of the 3x1 symbol ``X = [x, y, q]``."""
    import casadi as ca

    x, y, q = X[0], X[1], X[2]
    phi = q / problem.rho
    c, s = ca.cos(phi), ca.sin(phi)

    return KINDS[spec.type].gap_expression(problem.mobile, problem.fixed[spec.fixed], spec.mobile_index,
                                           spec.fixed_index, x, y, c, s)


def gap_function(problem: Problem, spec: ContactSpec) -> casadi.Function:
    """CasADi function ``[x, y, q] (3x1) -> g`` (scalar gap of one basic contact).

    Parameters
    ----------
    problem : Problem
        Supplies the polygons and ``rho`` (``phi = q / rho``).
    spec : ContactSpec
        The basic contact. Type B: ``g = n . ((x, y) + R(phi) v - a)``; type A:
        ``g = n_T(phi) . (m - (x, y) - R(phi) u0)`` (see the module docstring).

    Returns
    -------
    casadi.Function
        Named ``gap``, input ``p`` (3x1) [length], output ``g`` (1x1) [length]. Zero on the
        C-face, positive when separated, negative when penetrating (along the line of the
        contact edge, ignoring the edge's end points).
    """
    import casadi as ca

    X = ca.SX.sym("p", 3)
    return ca.Function("gap", [X], [_gap_expression(problem, spec, X)], ["p"], ["g"])


def gap_derivative_function(problem: Problem, spec: ContactSpec) -> casadi.Function:
    """CasADi function ``p (3x1) -> (g, grad (3x1), hess (3x3))`` by algorithmic differentiation.

    Build it once and call it many times when evaluating at many configurations;
    :func:`gap_derivatives` is the numpy convenience wrapper.
    """
    import casadi as ca

    X = ca.SX.sym("p", 3)
    g = _gap_expression(problem, spec, X)
    H, grad = ca.hessian(g, X)
    return ca.Function("gap_derivatives", [X], [g, grad, H], ["p"], ["g", "grad", "hess"])


def _as_point(p: ArrayLike) -> Array:
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"a configuration must be 3 finite numbers (x, y, q), got {np.asarray(p).tolist()!r}")
    return arr


def gap_derivatives(problem: Problem, spec: ContactSpec, p: ArrayLike) -> tuple[float, Array, Array]:
    """Gap, gradient and Hessian of one basic contact at ``p``, by algorithmic differentiation.

    Parameters
    ----------
    problem : Problem
        Supplies the polygons and ``rho``.
    spec : ContactSpec
        The basic contact.
    p : array_like, shape (3,)
        Configuration ``(x, y, q)`` [length].

    Returns
    -------
    g : float
        Gap [length].
    grad : array, shape (3,)
        ``dg/dp`` (dimensionless). On and off the C-face it equals ``n' = (n_x, n_y, n_q / rho)``
        (eq. 6 before normalization).
    hess : array, shape (3, 3)
        ``d^2 g / dp^2`` [1/length], symmetric. For type B it is ``diag(0, 0, v_q / rho^2)``
        (the gap is affine in ``(x, y)`` and ``n`` is constant).
    """
    f = gap_derivative_function(problem, spec)
    g, grad, H = f(_as_point(p))
    return float(g), np.array(grad, dtype=float).reshape(3), np.array(H, dtype=float).reshape(3, 3)


def c_face_curvature(problem: Problem, spec: ContactSpec, p: ArrayLike, direction: ArrayLike) -> float:
    r"""Normal curvature of the C-face of ``spec`` at ``p`` along a tangent direction.

    For a unit-speed curve ``gamma(s)`` on the level set ``g = g(p)`` through ``p`` with
    ``gamma'(0) = d / |d|``, differentiating ``g(gamma(s)) = const`` twice gives
    ``grad . gamma'' = -gamma'^T H gamma'``, so the normal curvature (Meusnier: the same for
    every such curve) is

    .. math:: \kappa = \hat n \cdot \gamma'' = -\frac{d^T H d}{|\nabla g|\,|d|^2},
              \qquad \hat n = \nabla g / |\nabla g| .

    Sign: ``n_hat`` points to the free side (``g > 0``). ``kappa > 0``: the C-face bends toward
    free space along ``d`` (the C-obstacle is locally concave there); ``kappa < 0``: it bends away
    (locally convex C-obstacle, like the outside of a cylinder); ``0`` along a ruling
    (``t_s``, Prop. 1).

    Parameters
    ----------
    problem : Problem
        Supplies the polygons and ``rho``.
    spec : ContactSpec
        The basic contact.
    p : array_like, shape (3,)
        Configuration ``(x, y, q)`` [length], normally on the C-face.
    direction : array_like, shape (3,)
        Direction ``d``; its component along the normal is discarded (the curvature is that of
        the projection of ``d`` onto the tangent plane).

    Returns
    -------
    float
        ``kappa`` [1/length].

    Raises
    ------
    ValueError
        If ``direction`` has no component in the tangent plane.
    """
    _, grad, H = gap_derivatives(problem, spec, p)
    d = _as_point(direction)
    gn = float(np.linalg.norm(grad))
    d = d - (float(d @ grad) / (gn * gn)) * grad
    dd = float(d @ d)
    if dd <= (1e-12 * float(np.linalg.norm(direction))) ** 2 or dd == 0.0:
        raise ValueError("the direction has no component in the tangent plane of the C-face")
    return -float(d @ H @ d) / (gn * dd)


def c_edge_curvature(problem: Problem, spec_i: ContactSpec, spec_j: ContactSpec, p: ArrayLike, *,
                     toward: ArrayLike | None = None, rel_tol: float = 1e-9) -> tuple[Array, Array]:
    r"""Unit tangent and curvature vector of the C-edge ``g_i = g_j = 0`` at ``p``.

    The tangent is ``t = unit(grad_i x grad_j)``. For the unit-speed curve ``gamma(s)`` with
    ``gamma' = t``, differentiating ``g_k(gamma(s)) = 0`` twice gives
    ``grad_k . gamma'' = -t^T H_k t`` (``k = i, j``), and ``gamma'' . t = 0`` (unit speed), so the
    curvature vector ``kappa = gamma''`` solves

    .. math:: \begin{bmatrix} \nabla g_i^T \\ \nabla g_j^T \\ t^T \end{bmatrix} \kappa
              = \begin{bmatrix} -t^T H_i t \\ -t^T H_j t \\ 0 \end{bmatrix} .

    ``|kappa|`` is the curvature ``1 / R`` of the C-edge and ``kappa / |kappa|`` its principal
    normal. The result does not depend on the sense of ``t``.

    Parameters
    ----------
    problem : Problem
        Supplies the polygons and ``rho``.
    spec_i, spec_j : ContactSpec
        The two basic contacts.
    p : array_like, shape (3,)
        Configuration ``(x, y, q)`` [length], normally on the C-edge (otherwise the curve is the
        intersection of the level sets through ``p``).
    toward : array_like, shape (3,), optional
        When given (usually ``p2 - p1``), ``t`` is oriented so that ``t . toward > 0``
        (``conventions.md``); otherwise ``t = unit(grad_i x grad_j)``.
    rel_tol : float
        Relative threshold of ``|grad_i x grad_j|`` below which the C-edge is degenerate.

    Returns
    -------
    tangent : array, shape (3,)
        Unit tangent (dimensionless).
    curvature : array, shape (3,)
        Curvature vector ``d^2 gamma / ds^2`` [1/length], orthogonal to ``tangent``.

    Raises
    ------
    IllPosedError
        If the two C-face normals are parallel (the faces are tangent: no transversal C-edge),
        or ``toward`` is orthogonal to the tangent.
    """
    x = _as_point(p)
    _, gi, Hi = gap_derivatives(problem, spec_i, x)
    _, gj, Hj = gap_derivatives(problem, spec_j, x)
    t = np.cross(gi, gj)
    nt = float(np.linalg.norm(t))
    if nt <= rel_tol * float(np.linalg.norm(gi) * np.linalg.norm(gj)):
        raise IllPosedError(
            f"degenerate C-edge: the C-face gradients {np.round(gi, 6).tolist()} and "
            f"{np.round(gj, 6).tolist()} are parallel, so the two contacts do not define a curve")
    t = t / nt
    if toward is not None:
        w = _as_point(toward)
        dot = float(t @ w)
        if abs(dot) <= rel_tol * max(1.0, float(np.linalg.norm(w))):
            raise IllPosedError("the direction `toward` is orthogonal to the C-edge tangent")
        t = t if dot > 0 else -t
    A = np.vstack((gi, gj, t))
    rhs = np.array([-(t @ Hi @ t), -(t @ Hj @ t), 0.0])
    return t, np.linalg.solve(A, rhs)
