r"""Fast path of the forward model for three and four contacts: the reference enumeration, pruned.

For ``K >= 3`` contacts the reference :class:`~synth.forward.reference.ForwardModel` prepares all ``4**K`` mode
assignments (64 or 256): every *singular* one (more than three velocity constraints, 22 of 64 and 163 of 256) by an
SVD of its own, and the jammed outcome's force family by a vertex enumeration over every subset of its constraints
(792 five-dimensional subsets for four contacts): milliseconds per state. :class:`PrunedModel` computes the same
prediction with far less, by what the sign conditions imply:

* **The regular assignments** (at most three velocity constraints) are prepared exactly as the reference prepares
  them (the same arrays, the same batched inverse, the same test rows and thresholds: the same accepted
  assignments and the same solutions, to the last bit).
* **The singular assignments** all have the velocity ``v_o = 0`` when the velocity rows ``n'_k, v_f_k`` of each
  (and its force columns) decisively span ``R^3`` - checked from the determinants of their 3x3 minors, a lower
  bound on the third singular value of the assignment's system. Their tests are on the velocity alone (their
  forces are a family), so each is an accepted member of one zero-velocity group whose solution is the force
  family of the all-stick assignment. Only two of them are prepared: the first one (it places the group in the
  output order) and the all-stick one (its family). The others would change nothing.
* **The force family** at ``v_o = 0`` is the polytope ``{lam : sum_k lam_n_k n'_k + lam_t_k v_f_k = -B v_c,
  every lam_k in its friction cone}``. Its vertices are the forces of the regular assignments with three force
  unknowns and zero velocity (each vertex leaves exactly three free force coordinates: a contact inside its cone
  has two, one on a cone edge one, a separated one none); its extreme rays, the null vectors of the assignments
  with four force unknowns that satisfy the cone constraints. The representative is the centroid of the distinct
  vertices and the ranges follow from the vertices and rays, as in :func:`synth.forward.polytope.polyhedron_ranges`.

Whatever cannot be decided decisively - a system near singular, a vertex or ray on the boundary of the cones within
a relative ``1e-7``, two vertices nearly but not exactly equal, a force nearly constant along a ray, a family whose
width is near the reference's threshold, a group without an exact member - makes :func:`predict_pruned` return
``None``, and :func:`synth.forward.predict` runs the reference.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError
from synth.forward.assignments import _tables
from synth.forward.reference import ForwardModel
from synth.forward.results import GROUP_FACTOR, STICK, Prediction
from synth.geometry.state import ContactState
from synth.model.damping import damping_defect

__all__ = ["PrunedModel", "predict_pruned"]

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


#: The column triples left out of a 3x4 matrix, one per column: its signed minors are a null vector.
_MINORS = ((1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2))


class PrunedModel(ForwardModel):
    """The :class:`ForwardModel` of a three- or four-contact state with only the assignments that can matter
    prepared (see the module docstring); its :meth:`predict` is the reference's, or raises :class:`_Doubt`.

    Raises
    ------
    _Doubt
        The state is outside what the pruning decides (degenerate contacts, an ill-conditioned system, invalid
        input: the reference then decides or raises).
    """

    def __init__(self, state: ContactState, *, tol: float = 1e-9) -> None:
        K = len(state.contacts)
        if K not in (3, 4) or type(tol) is not float or not 0.0 < tol < 1.0:
            raise _Doubt("not three or four contacts, or an unusual tol")
        self.tol = tol
        B = np.asarray(state.damping, dtype=float)
        if damping_defect(B) is not None:
            raise _Doubt("damping not SPD (the reference raises)")
        Bl = B.tolist()
        self.K, self.B, self._Bl = K, B, Bl
        self.beta = beta = max(Bl[0][0], Bl[1][1], Bl[2][2])
        self.Bh = Bh = B / beta
        N = np.asarray(state.N, dtype=float).reshape(3, K)
        F = np.asarray(state.F, dtype=float).reshape(3, K)
        mu = np.asarray(state.mu, dtype=float).reshape(K)
        if not (np.all(np.isfinite(N)) and np.all(np.isfinite(F)) and np.all(np.isfinite(mu))) or np.any(mu < 0):
            raise _Doubt("contact data not finite or mu < 0 (the reference raises)")
        self.N, self.F, self.mu = N, F, mu
        Wh = np.linalg.inv(Bh)
        self.nhat = nhat = N / np.linalg.norm(N, axis=0)
        self.fhat = fhat = F / np.linalg.norm(F, axis=0)
        (sel, is_reg, codes, u_, cidx, sgn, pair, tests, pos3, rows4, E1, E2, code_list,
         self._allstick) = _pruning_tables(K)
        D = 2 * K
        # The reference's universal rows and columns, normalized (the same operations: the same numbers).
        Rall = np.empty((D, 3))
        Rall[0::2] = N.T
        Rall[1::2] = F.T
        Rall /= np.linalg.norm(Rall, axis=1)[:, None]
        Call = np.empty((3, 4 * K))
        Call[:, 0::4] = N
        Call[:, 1::4] = F
        Call[:, 2::4] = N - mu * F
        Call[:, 3::4] = N + mu * F
        cnorm = np.linalg.norm(Call, axis=0)
        Call /= cnorm
        WC = Wh @ Call
        Gram = Rall @ WC
        w = float(np.max(np.abs(Wh).sum(axis=0)))
        # Every singular assignment decisively of velocity rank 3: sigma_3 of its system R_u Wh C_u is at least
        # that of any 3x3 block R_I Wh C_J, >= sigma_min(R_I) sigma_min(C_J) / lambda_max(Bh), and a 3x3 matrix of
        # unit rows has sigma_min >= (2/3) |det|; against the reference's rank threshold tol w. The rows and columns
        # of every singular assignment contain those of one with four unknowns: only those need the bound.
        R4 = Rall[rows4]  # (n4, 4, 3): their velocity rows
        dr = np.max(np.abs(np.linalg.det(R4[:, _MINORS, :])), axis=1)
        E = E1 + E2 * np.concatenate([np.zeros(K), mu])[None, :, None]
        H = np.concatenate([N, F], axis=1)[None, :, :] @ E  # (n4, 3, 4): their force columns, lam -> force
        hn = np.linalg.norm(H, axis=1)
        Hn = H / hn[:, None, :]
        minors = np.linalg.det(Hn[:, :, _MINORS].transpose(0, 2, 1, 3)) * np.array([1.0, -1.0, 1.0, -1.0])
        dc = np.max(np.abs(minors), axis=1)
        if not np.all(dr * dc * (4.0 / 9.0) / float(np.linalg.eigvalsh(Bh)[-1]) > RANK_MARGIN * tol * w):
            raise _Doubt("a singular assignment whose velocity rows do not decisively span R^3")
        # The prepared assignments: the regular ones, the first singular one and the all-stick one, in order.
        nm = sel.size
        self.codes = codes
        self._codes = code_list
        M = np.where(pair, Gram[:, cidx].transpose(1, 0, 2), 0.0)
        ar = np.arange(D)
        M[:, ar, ar] += (~u_) * w
        ri = np.flatnonzero(is_reg)
        Pinv = np.zeros((nm, D, D))
        try:
            inv = np.linalg.inv(M[ri])
        except np.linalg.LinAlgError:
            raise _Doubt("a singular regular system") from None
        good = np.abs(inv).sum(axis=1).max(axis=1) * w * tol < 0.1
        if not np.all(good):
            raise _Doubt("a regular assignment the reference treats as singular")
        Pinv[ri] = inv
        self.null: dict[int, Array] = {}
        for i in np.flatnonzero(~is_reg).tolist():
            U, S, Vt = np.linalg.svd(M[i])
            r = int(np.sum(S > tol * w))
            Pinv[i] = Vt[:r].T @ (U[:, :r].T / S[:r, None])
            if r < D:
                self.null[i] = Vt[r:].T
        Q = -Pinv @ (Rall[None, :, :] * u_[:, :, None])
        VEL = WC[:, cidx].transpose(1, 0, 2) * u_[:, None, :]
        inv_c = 1.0 / cnorm[cidx]
        P = np.zeros((nm, 2 * K, D))
        kk = np.arange(K)
        P[:, kk, 2 * kk] = u_[:, 0::2] * inv_c[:, 0::2]
        P[:, K + kk, 2 * kk + 1] = u_[:, 1::2] * inv_c[:, 1::2]
        P[:, K + kk, 2 * kk] = sgn * mu * inv_c[:, 0::2]
        self.Q, self.VEL, self.P = Q, VEL, P
        for j, Nn in self.null.items():
            vn = VEL[j] @ Nn
            if not float(np.max(np.abs(vn))) <= 1e-3 * GROUP_FACTOR * tol * max(1.0, float(np.max(np.abs(VEL[j])))):
                raise _Doubt("a singular assignment without a decisively unique velocity")
        self.regular = is_reg.tolist()
        self.vfam = [False] * nm
        X = np.concatenate([VEL, P], axis=1) @ Q
        X[:, 0, 0] += 1.0
        X[:, 1, 1] += 1.0
        X[:, 2, 2] += 1.0
        nl = 3 + 2 * K
        A = np.zeros((3 + 2 * K + 3 + 4 * K + 7 * K, nl))
        A[:nl, :nl] = np.eye(nl)
        A[nl:nl + 3, :3] = Bh
        o = nl + 3
        A[o:o + K, :3], A[o + K:o + 2 * K, :3] = N.T, F.T
        A[o + 2 * K:o + 3 * K, :3], A[o + 3 * K:o + 4 * K, :3] = nhat.T, fhat.T
        o += 4 * K
        for k in range(K):
            r = o + 7 * k
            A[r, :3], A[r + 1, :3] = nhat[:, k], -nhat[:, k]
            A[r + 2, :3], A[r + 3, :3] = fhat[:, k], -fhat[:, k]
            A[r + 4, 3 + k] = 1.0
            A[r + 5, 3 + k], A[r + 5, 3 + K + k] = mu[k], -1.0
            A[r + 6, 3 + k], A[r + 6, 3 + K + k] = mu[k], 1.0
        Big = A @ X
        Big[:, nl:nl + 3] -= Bh
        self.nphys = nl + 3 + 2 * K
        self.nout = o
        Big[:, o:] *= tests
        self.thr = -tol * np.maximum(1.0, np.abs(Big[:, o:]).sum(axis=2))
        self.Big = Big
        self.phys = np.concatenate([np.ones(3), np.full(2 * K + 3, beta), np.ones(2 * K)])
        self.fam: dict[int, tuple[Array, Array, Array]] = {}
        for j, Nn in self.null.items():
            if j != self._allstick:
                continue  # the first singular assignment's family is never used (its modes are not implied)
            crow: list[Array] = []
            for k, ck in enumerate(self._codes[j]):
                if ck == 0:
                    continue
                e = np.zeros(2 * K)
                e[k] = 1.0
                crow.append(e)
                if ck == STICK:
                    for sg in (-1.0, 1.0):
                        e = np.zeros(2 * K)
                        e[k], e[K + k] = mu[k], sg
                        crow.append(e)
            Cl = np.array(crow).reshape(len(crow), 2 * K)
            Ld = P[j] @ Nn
            self.fam[j] = (Cl, Ld, Cl @ Ld)
        # For the force family at v_o = 0: the assignments with three force unknowns (vertices) ...
        self._vert_rows = Big[pos3, :3 + 2 * K]  # rows of (V, lam) in the scaled command
        # ... and the null vectors of those with four (rays), lam = E u: the signed minors of their columns
        if np.any(np.linalg.norm(minors, axis=1) < 1e3 * DOUBT):
            raise _Doubt("force columns of a four-unknown assignment nearly of rank 2 (a plane of rays)")
        rays = np.einsum("aij,aj->ai", E, minors / hn)  # (n4, 2K) directions in lam
        rays /= np.max(np.abs(rays), axis=1)[:, None]
        self._rays = np.concatenate([rays, -rays])
        free = np.abs(E).sum(axis=2) > 0.0  # the lam components each ray moves (the others stay 0)
        self._ray_free = np.concatenate([free, free])

    # -----------------------------------------------------------------------------------------------

    def _predict(self, v: Array) -> Prediction:
        vx, vy, vq = v.tolist()
        s = math.sqrt(vx * vx + vy * vy + vq * vq)
        if s == 0.0:
            raise _Doubt("zero command")
        self._vh = v / s
        return super()._predict(v)

    def _force_family(self, V: Array, vh: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        raise _Doubt("a group without an exact member (the reference ranges its forces)")

    def _family_forces(self, c0: Array, Cn: Array, lam0: Array,
                       Ld: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        """The all-stick family ``{lam0 + Ld y : c0 + Cn y >= 0}`` from the vertices and rays of the cones (the
        module docstring), with the reference's representative (the centroid of the distinct vertices) and
        ranges; raise :class:`_Doubt` where a decision is within :data:`DOUBT`."""
        tol = self.tol
        Cl = self.fam[self._allstick][0]
        cn = np.linalg.norm(Cl, axis=1)
        rn = np.linalg.norm(Cn, axis=1)
        if np.any(rn < 1e-3 * cn):
            raise _Doubt("a cone constraint nearly constant on the force family")
        sf = max(1.0, float(np.max(np.abs(lam0))))
        rows = self._vert_rows @ self._vh  # (n3, 3 + 2K): V, lam of each three-unknown assignment
        V, lam = rows[:, :3], rows[:, 3:]
        vm = np.max(np.abs(V), axis=1)
        if np.any((vm > 1e-9) & (vm < 1e-5)):
            raise _Doubt("a three-unknown assignment with a velocity near zero")
        lam = lam[vm <= 1e-9]
        S = np.maximum(1.0, np.max(np.abs(lam), axis=1, initial=0.0))
        g = (lam @ Cl.T) / cn / S[:, None]  # cone constraints, relative
        # the active constraints (separated contacts, the cone edge of a sliding one) are zero to rounding
        gmin = np.where(np.abs(g) <= 1e-12, math.inf, g).min(axis=1, initial=math.inf)
        if np.any((gmin > -DOUBT) & (gmin < DOUBT)):
            raise _Doubt("a vertex of the force family on the boundary of a cone")
        verts = lam[gmin >= DOUBT]
        if verts.shape[0] == 0:
            return None  # empty, decisively (no vertex near the cones either)
        sc = np.maximum(1.0, np.max(np.abs(verts), axis=1))
        dist = np.max(np.abs(verts[:, None, :] - verts[None, :, :]), axis=2) / sc[:, None]
        near = np.tril(dist <= 1e-12, k=-1)
        if np.any(np.tril((dist > 1e-12) & (dist < DOUBT), k=-1)):
            raise _Doubt("two vertices of the force family nearly equal")
        Vt = verts[~np.any(near, axis=1)]  # the first of each set of equal vertices
        lo, hi = Vt.min(axis=0), Vt.max(axis=0)
        # rays: null vectors (either sign) inside every cone
        X = self._rays
        gr = (X @ Cl.T) / cn
        gr = np.where(np.abs(gr) <= 1e-12, math.inf, gr)
        inside = np.all(gr > -DOUBT, axis=1)
        if np.any(inside & np.any(gr < DOUBT, axis=1)):
            raise _Doubt("a ray of the force family on the boundary of a cone")
        if np.any(inside):
            comp = np.where(self._ray_free[inside], X[inside], 0.0)
            if np.any(self._ray_free[inside] & (np.abs(comp) < DOUBT)):
                raise _Doubt("a force nearly constant along a ray")
            hi = np.where(np.any(comp > 0.0, axis=0), math.inf, hi)
            lo = np.where(np.any(comp < 0.0, axis=0), -math.inf, lo)
        lam_c = Vt.mean(axis=0)
        width = float(np.max(hi - lo))
        thr = GROUP_FACTOR * tol * sf
        if 0.5 * thr < width < 2.0 * thr:
            raise _Doubt("force family width near the threshold")
        return lam_c, ((lo, hi) if width > thr else None)


def predict_pruned(state: ContactState, v_c: Any, *, tol: float = 1e-9) -> Prediction | None:
    """The prediction of :func:`synth.forward.predict` for three or four contacts, or ``None`` when the pruned
    model cannot decide it as the reference would (then the reference runs)."""
    try:
        return PrunedModel(state, tol=tol).predict(v_c)
    except (_Doubt, InputError, np.linalg.LinAlgError, FloatingPointError):
        return None

