r"""The forward model of three and four contacts for one command: the pruned enumeration, solved for that command.

:class:`DirectModel` decides the reference's prediction from the assignments that can matter
(:mod:`synth.forward.pruning`), solved for the one command at hand, with small numpy operations:

* **Regular assignments** (at most three velocity constraints) as compact ``3 x 3`` systems: the reference's
  system ``M`` of an assignment is block diagonal (its unused slots are ``w I``), so its used block ``M_u``
  (``m x m``, ``m <= 3``, padded to ``3 x 3`` with ``w``) has the same inverse; ``Q = -M_u^-1 R_u`` gives
  ``v_o = (I + Wh C_u Q) vh`` and the forces ``lam = P_u Q vh`` (``R_u`` the assignment's unit rows, ``C_u`` its
  unit columns, ``P_u`` normalized variables -> forces). Each test row is the linear map of ``vh`` the reference
  builds (``A X``), so that its threshold ``-tol max(1, |row|_1)`` is the reference's.
* **Singular assignments** (four or more velocity constraints) all have ``v_o = 0`` and pass their (velocity-only)
  tests when the velocity rows of each decisively span ``R^3`` - checked from the 3x3
  minors of the rows and columns of the assignments with four unknowns (one batched cross product over the distinct
  triples). They form one zero-velocity group with the regular assignments of zero velocity; its solution is the
  all-stick force family ``{lam : sum_k lam_n_k n'_k + lam_t_k v_f_k = -B v_c, lam_k in its cone}``, ranged from
  its vertices (the regular three-unknown assignments of zero velocity) and its rays (the four-unknown assignments'
  null vectors). Its reference particular solution ``lam0``
  (the minimum-norm one, in the normalized variables) is ``z0 = -(Wh C)^+ vh``; its null space that of ``C``.
* Groups by velocity, exact members, labels and the solutions are formed as in the reference's ``_predict`` (its
  :meth:`~synth.forward.reference.ForwardModel._solution_row` and ``_solution`` build the :class:`Solution`).

Every decision the reference makes with a tolerance is made here with a margin: a test value within a factor 2 of
its threshold, an implied mode, a label or a grouping distance within a factor 2 of the reference's tolerance, a
velocity between ``1e-9`` and ``1e-5`` (neither zero nor decisively not), a system the reference may treat as
singular, a state whose singular assignments are not decisively of velocity rank 3 (parallel normals, coincident
contact points, a zero lever arm), a non-zero velocity group without an exact member: :class:`_Doubt`, and
:func:`predict_direct` returns ``None`` so that :func:`synth.forward.predict` runs the reference.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError
from synth.forward.assignments import _tables
from synth.forward.pruning import DOUBT, RANK_MARGIN, _Doubt, _pruning_tables
from synth.forward.reference import ForwardModel
from synth.forward.results import GROUP_FACTOR, STICK, Prediction, Solution
from synth.geometry.state import ContactState

__all__ = ["DirectModel", "predict_direct"]

#: A decision whose value is within this factor of the reference's threshold (either side) is in doubt.
MARGIN = 2.0


def _triples(groups: Any) -> tuple[Any, Any]:
    """The distinct sorted index triples of ``groups`` (n, 4) left out one at a time (the order of ``_MINORS``), and
    for each group the positions of its four triples in that list, ``(T, 3)`` and ``(n, 4)``."""
    leave = ((1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2))
    trip = groups[:, leave]  # (n, 4, 3)
    uniq, inv = np.unique(trip.reshape(-1, 3), axis=0, return_inverse=True)
    return uniq.astype(np.intp), inv.reshape(groups.shape[0], 4).astype(np.intp)


@cache
def _direct_tables(K: int) -> tuple[Any, ...]:
    """Index tables of :class:`DirectModel` (depend on ``K`` only).

    ``slots`` / ``cols`` (nr, 3): the used constraint slots and force columns of the regular assignments (in
    enumeration order), padded with ``2K`` / ``4K`` (a zero row / column); ``padw`` (nr, 3, 3) the padded diagonal;
    ``tmask`` (nr, 1, 7K) their test rows (contact-major, as the reference's); ``pos3`` those with three unknowns;
    ``perm`` the order of the unit vectors (rows ``n'_k, v_f_k``, then the reference's ``4K`` columns, then zero)
    among ``[N, F, N - mu F, N + mu F, 0]``; ``trip`` / ``tpos`` the distinct vector triples of the row and column
    minors of the four-unknown assignments and each one's eight (four row minors, four column minors); ``cols4``
    their columns and ``E`` their lam maps ``(E1, E2)`` (:func:`~synth.forward.pruning._pruning_tables`); then the
    regular assignments' positions, the first singular assignment's, the all-stick one's, and the regular
    assignments' codes.
    """
    codes, used, colidx, size, _, _, t_reg, _, _ = _tables(K)
    D = 2 * K
    reg = np.flatnonzero(size <= 3)
    nr = reg.size
    slots = np.full((nr, 3), D, dtype=np.intp)
    cols = np.full((nr, 3), 4 * K, dtype=np.intp)
    for a, i in enumerate(reg.tolist()):
        for p, j in enumerate(np.flatnonzero(used[i]).tolist()):
            slots[a, p], cols[a, p] = j, colidx[i, j]
    padw = (slots == D)[:, :, None] * np.eye(3)
    tmask = t_reg[reg][:, None, :].astype(float)
    pos3 = np.flatnonzero(size[reg] == 3)
    kk = np.arange(K)
    perm = np.concatenate([np.stack([kk, K + kk], axis=1).ravel(), [4 * K],
                           np.stack([kk, K + kk, 2 * K + kk, 3 * K + kk], axis=1).ravel(), [4 * K]])
    sing = np.flatnonzero(size > 3)
    allstick = int(np.flatnonzero(np.all(codes == STICK, axis=1))[0])
    _, _, _, _, _, _, _, _, _, rows4, E1, E2, _, _ = _pruning_tables(K)
    four = np.flatnonzero(size == 4)
    cols4 = np.array([colidx[i][used[i]] for i in four.tolist()], dtype=np.intp).reshape(four.size, 4)
    rtrip, rpos = _triples(rows4)
    ctrip, cpos = _triples(cols4)
    trip = np.concatenate([rtrip, ctrip + D + 1])
    tpos = np.concatenate([rpos, cpos + rtrip.shape[0]], axis=1)
    # the force entries of the column map U (4K + 1, 3 + 2K): flat positions, coefficient (index into
    # [mu, 1, -mu]) and column (for its norm)
    ent: list[tuple[int, int, int]] = []
    for k in range(K):
        ent += [(4 * k, 3 + k, K), (4 * k + 1, 3 + K + k, K), (4 * k + 2, 3 + k, K), (4 * k + 2, 3 + K + k, K + 1 + k),
                (4 * k + 3, 3 + k, K), (4 * k + 3, 3 + K + k, k)]
    uI = np.array([r * (3 + D) + c for r, c, _ in ent], dtype=np.intp)
    aI = np.array([[a for _, _, a in ent], [r for r, _, _ in ent]], dtype=np.intp)
    out = (slots, cols, padw, tmask, pos3, perm, trip, tpos, cols4, np.stack([E1, E2]), uI, aI)
    for x in out:
        x.setflags(write=False)
    return (*out, reg.tolist(), int(sing[0]), allstick, [tuple(r) for r in codes[reg].tolist()])


#: The signs of the minors that make a null vector of a 3x4 matrix.
_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])


class DirectModel(ForwardModel):
    """The prediction of :func:`synth.forward.predict` for a three- or four-contact state, computed for the
    command given to :meth:`predict` (see the module docstring); raises :class:`_Doubt` where it cannot decide
    exactly as the reference would.

    Raises
    ------
    _Doubt
        Degenerate contacts, an ill-conditioned system, a decision within the margin, invalid input.
    """

    def __init__(self, state: ContactState, *, tol: float = 1e-9) -> None:
        K = len(state.contacts)
        if K not in (3, 4) or type(tol) is not float or not 0.0 < tol < 1.0:
            raise _Doubt("not three or four contacts, or an unusual tol")
        self.tol = tol
        B = np.asarray(state.damping, dtype=float)
        if B.shape != (3, 3) or _damping_doubt(Bl := B.tolist()):
            raise _Doubt("damping not SPD (the reference raises)")
        self.K, self.B, self._Bl = K, B, Bl
        self.beta = beta = max(Bl[0][0], Bl[1][1], Bl[2][2])
        self.Bh = Bh = B / beta
        Wh = np.array(_inv3([[b / beta for b in r] for r in Bl]))
        N, F, mu = state.N, state.F, state.mu
        self.N, self.F, self.mu = N, F, mu
        (slots, cols, padw, tmask, pos3, perm, trip, tpos, cols4, Em, uI, aI, self._reg, self._first,
         self._allstick, self._rcodes) = _direct_tables(K)
        D = 2 * K
        # Every vector once, unnormalized, then in the reference's order: the rows n'_k, v_f_k (D), zero (the
        # padding row), the columns n'_k, v_f_k, n'_k - mu v_f_k, n'_k + mu v_f_k (4K), zero (the padding column).
        mF = mu * F
        raw = np.concatenate([N, F, N - mF, N + mF, _ZERO], axis=1).T[perm]  # (D + 4K + 2, 3)
        nrm = np.sqrt(np.einsum("ij,ij->i", raw, raw))
        if not (np.isfinite(nrm).all() and mu.min() >= 0.0):
            raise _Doubt("contact data not finite or mu < 0 (the reference raises)")
        nrm[D] = nrm[-1] = 1.0
        unit = raw / nrm[:, None]
        self.w = w = float(np.abs(Wh).sum(axis=0).max())
        # Singular assignments decisively of velocity rank 3 (a lower bound on the third singular value, over the
        # distinct triples; the largest eigenvalue of Bh is at most its trace).
        det = _det3(unit, trip)[tpos]  # (n4, 8): the row minors, then the column minors
        ad = np.abs(det)
        minors = det[:, 4:] * _SIGNS
        if not ((ad[:, :4].max(axis=1) * ad[:, 4:].max(axis=1)).min() * (4.0 / 9.0)
                > RANK_MARGIN * tol * w * (Bh[0, 0] + Bh[1, 1] + Bh[2, 2])):
            raise _Doubt("a singular assignment whose velocity rows do not decisively span R^3")
        if np.einsum("ij,ij->i", minors, minors).min() < (1e3 * DOUBT) ** 2:
            raise _Doubt("force columns of a four-unknown assignment nearly of rank 2 (a plane of rays)")
        # The regular assignments' compact systems M_u = R_u Wh C_u (padded with w on the diagonal).
        Rall, Call = unit[:D + 1], unit[D + 1:]
        WC = Call @ Wh  # (4K + 1, 3): Wh c (Wh symmetric)
        M = (Rall @ WC.T)[slots[:, :, None], cols[:, None, :]] + padw * w
        inv = _inv3_batched(M)
        if not np.abs(inv).sum(axis=1).max() * w * tol < 0.1 / MARGIN:
            raise _Doubt("a regular assignment the reference may treat as singular")
        # What each column does per unit of its variable: velocity Wh c and forces (lam_n, lam_t).
        cn = nrm[D + 1:]
        U = np.zeros((4 * K + 1, 3 + D))
        U[:, :3] = WC
        U.ravel()[uI] = np.concatenate([mu, _ONE, -mu])[aI[0]] / cn[aI[1]]
        X = -(U[cols].transpose(0, 2, 1) @ (inv @ Rall[slots]))  # (nr, 3 + D, 3): (v_o, lam) = X vh
        X[:, :3, :] += _EYE
        self.X = X
        nh, fh = unit[0:D:2], unit[1:D:2]  # (K, 3)
        self.nhat, self.fhat = nhat, fhat = nh.T, fh.T
        # The 7 test rows of each contact on (v_o, lam) (contact-major, as the reference's).
        At = np.zeros((K, 7, 3 + D))
        At[:, :4, :3] = np.stack([nh, -nh, fh, -fh], axis=1)
        kk = np.arange(K)
        At[kk, 4, 3 + kk] = 1.0
        At[kk, 5, 3 + kk] = At[kk, 6, 3 + kk] = mu
        At[kk, 5, 3 + K + kk] = -1.0
        At[kk, 6, 3 + K + kk] = 1.0
        T = (X.transpose(0, 2, 1) @ At.reshape(7 * K, 3 + D).T) * tmask  # (nr, 3, 7K): component-major
        self.T = T
        aT = np.abs(T)
        self.thr = -tol * np.maximum(1.0, aT[:, 0] + aT[:, 1] + aT[:, 2])
        self.Aout = np.concatenate([Bh, N, F, nhat, fhat], axis=1).T  # (3 + 4K, 3): reaction, speeds from v_o
        self._pos3 = pos3
        self._Wh, self._cn, self._Ca, self._cols4, self._Em = Wh, cn, Call, cols4, Em
        self._minors = minors
        self.nout = 3 + 2 * K + 3 + 4 * K
        self.nphys = 3 + 2 * K + 3 + 2 * K
        self.phys = np.concatenate([np.ones(3), np.full(2 * K + 3, beta), np.ones(2 * K)])

    # -----------------------------------------------------------------------------------------------

    def _implied_sure(self, V: list[float], gap: list[float], slip: list[float]) -> tuple[int, ...]:
        """:meth:`ForwardModel._implied`, or :class:`_Doubt` when a value is within :data:`MARGIN` of ``tv``."""
        tv = self.tol * max(1.0, abs(V[0]), abs(V[1]), abs(V[2]))
        for x in gap + slip:
            if tv / MARGIN < abs(x) <= tv * MARGIN:
                raise _Doubt("a separating or sliding speed near the tolerance")
        return self._implied(V, gap, slip)

    def _check_labels(self, lam_n: list[float], lam: list[float], slip: list[float], V: list[float]) -> None:
        """:class:`_Doubt` when a label of :meth:`ForwardModel._labels` is within :data:`MARGIN` of its threshold."""
        tol = self.tol
        tv = tol * max(1.0, abs(V[0]), abs(V[1]), abs(V[2]))
        tf = tol * max([1.0] + [abs(x) for x in lam])
        for x in lam_n:
            if tf / MARGIN < x <= tf * MARGIN:
                raise _Doubt("a normal force near the tolerance")
        for x in slip:
            if tv / MARGIN < abs(x) <= tv * MARGIN:
                raise _Doubt("a sliding speed near the tolerance")

    def _predict(self, v: Array) -> Prediction:
        vx, vy, vq = v.tolist()
        s = math.sqrt(vx * vx + vy * vy + vq * vq)
        if s == 0.0:
            raise _Doubt("zero command")
        K, tol = self.K, self.tol
        vh = v / s
        T = self.T
        vals = vh[0] * T[:, 0] + vh[1] * T[:, 1] + vh[2] * T[:, 2]  # (nr, 7K)
        thr = self.thr
        sure = (vals >= thr / MARGIN).all(axis=1)
        if not ((vals < MARGIN * thr).any(axis=1) | sure).all():
            raise _Doubt("a test value near its threshold")
        xall = self.X @ vh  # (nr, 3 + 2K): v_o, lam of every regular assignment
        acc = np.flatnonzero(sure).tolist()
        # Candidates in enumeration order: (V, row, regular index or -1 / -2, exact, position); the two
        # zero-velocity singular assignments (the first one, the all-stick one) at their positions.
        cands: list[tuple[list[float], Array | None, int, bool, int]] = []
        reg = self._reg
        g0 = 3 + 2 * K + 3 + 2 * K
        if acc:
            x = xall[acc]
            out = x[:, :3] @ self.Aout.T
            out[:, :3] -= self.Bh @ vh
            Y = np.concatenate([x, out], axis=1)  # the reference's output rows
            for a, y, yl in zip(acc, Y, Y.tolist(), strict=True):
                Vl = yl[:3]
                cls = self._implied_sure(Vl, yl[g0:g0 + K], yl[g0 + K:g0 + 2 * K])
                cands.append((Vl, y, a, cls == self._rcodes[a], reg[a]))
        zero = [0.0, 0.0, 0.0]
        cands += [(zero, None, -1, False, self._first), (zero, None, -2, False, self._allstick)]
        cands.sort(key=lambda c: c[4])
        groups: list[list[tuple[list[float], Array | None, int, bool, int]]] = []
        for c in cands:
            Vl = c[0]
            g_tol = GROUP_FACTOR * tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
            for members in groups:
                Wl = members[0][0]
                d = max(abs(Wl[0] - Vl[0]), abs(Wl[1] - Vl[1]), abs(Wl[2] - Vl[2]))
                if g_tol / MARGIN < d <= g_tol * MARGIN:
                    raise _Doubt("two velocities near the grouping distance")
                if d <= g_tol:
                    members.append(c)
                    break
            else:
                vm = max(abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
                if 1e-9 < vm < 1e-5:
                    raise _Doubt("a velocity near but not at zero")
                groups.append([c])
        sols: list[Solution] = []
        for members in groups:
            sol = self._group(members, s, v, vh, xall)
            if sol is not None:
                sols.append(sol)
        if not sols:
            return Prediction("none", ())
        return Prediction("unique" if len(sols) == 1 else "ambiguous", tuple(sols))

    def _group(self, members: list[tuple[list[float], Array | None, int, bool, int]], s: float, v: Array,
               vh: Array, xall: Array) -> Solution | None:
        """The reference's ``_group_solution`` for one group of candidates."""
        K = self.K
        g0 = 3 + 2 * K + 3 + 2 * K
        for Vl, y, _, ex, _ in members:
            if ex and y is not None:
                yl = y.tolist()
                self._check_labels(yl[3:3 + K], yl[3:3 + 2 * K], yl[g0 + K:g0 + 2 * K], Vl)
                return self._solution_row(y, s, v)
        if not any(m[2] == -2 for m in members):
            raise _Doubt("a group without an exact member (the reference ranges its forces)")
        # The zero-velocity group: the all-stick family at v_o = 0.
        ff = self._zero_family(vh, xall)
        if ff is not None:
            lam = ff[0]
            ll = lam.tolist()
            self._check_labels(ll[:K], ll, [0.0] * K, [0.0, 0.0, 0.0])
            return self._solution(np.zeros(3), lam, ff[1], None, s, v)
        regular = [m for m in members if m[2] >= 0]
        if regular and regular[0][1] is not None:
            y = regular[0][1]
            yl = y.tolist()
            self._check_labels(yl[3:3 + K], yl[3:3 + 2 * K], yl[g0 + K:g0 + 2 * K], regular[0][0])
            return self._solution_row(y, s, v)
        return None

    def _zero_family(self, vh: Array, xall: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        """The all-stick force family at ``v_o = 0``: its representative (the
        centroid of its distinct vertices) and ranges, ``None`` when it is empty; :class:`_Doubt` where a decision
        is within :data:`DOUBT`. Its vertices are the forces of the three-unknown assignments (all of zero velocity
        here), its rays the four-unknown assignments' null vectors."""
        K, tol, D = self.K, self.tol, 2 * self.K
        mu = self.mu
        rows = xall[self._pos3]
        vm = np.abs(rows[:, :3]).max(axis=1)
        if ((vm > 1e-9) & (vm < 1e-5)).any():
            raise _Doubt("a three-unknown assignment with a velocity near zero")
        lam = rows[vm <= 1e-9, 3:]
        # the cone constraints lam_n >= 0, mu lam_n -+ lam_t >= 0, each divided by its norm
        ln, lt = lam[:, :K], lam[:, K:]
        cs = 1.0 / np.sqrt(1.0 + mu * mu)
        g = np.concatenate([ln, (mu * ln - lt) * cs, (mu * ln + lt) * cs], axis=1)
        g /= np.maximum(1.0, np.abs(lam).max(axis=1, initial=0.0))[:, None]
        # the active constraints (separated contacts, the cone edge of a sliding one) are zero to rounding
        gmin = np.where(np.abs(g) <= 1e-12, math.inf, g).min(axis=1, initial=math.inf)
        if ((gmin > -DOUBT) & (gmin < DOUBT)).any():
            raise _Doubt("a vertex of the force family on the boundary of a cone")
        verts = lam[gmin >= DOUBT]
        if verts.shape[0] == 0:
            return None  # empty, decisively (no vertex near the cones either)
        # the family's particular solution of the reference (minimum norm in the normalized variables) and null
        # space (that of the unit columns n'_k, v_f_k): for the scale of its forces and the constant-row check
        kk = np.arange(K)
        ia = np.concatenate([4 * kk, 4 * kk + 1])
        ca, pa = self._Ca[ia], 1.0 / self._cn[ia]  # (D, 3) unit columns n'_0.., v_f_0..; lam = pa z
        # lam0 = pa (Wh ca)^+ vh through the 3x3 Gram matrix (Wh ca has full column rank 3 here)
        WCa = ca @ self._Wh
        lam0 = pa * (WCa @ (np.array(_inv3((WCa.T @ WCa).tolist())) @ vh))
        Cl = np.zeros((3 * K, D))
        Cl[kk, kk] = 1.0
        Cl[K + kk, kk] = Cl[2 * K + kk, kk] = mu
        Cl[K + kk, K + kk] = -1.0
        Cl[2 * K + kk, K + kk] = 1.0
        cn2 = np.einsum("ij,ij->i", Cl, Cl)
        # |Cl_i diag(pa) N|^2 over an orthonormal basis N of null(ca^T): the squared norm of the row minus that of
        # its projection on range(ca), |w|^2 - (w ca) (ca^T ca)^-1 (ca^T w^T)
        Rw = Cl * pa
        RC = Rw @ ca
        null2 = np.einsum("ij,ij->i", Rw, Rw) - np.einsum("ij,ij->i", RC @ np.array(_inv3((ca.T @ ca).tolist())), RC)
        if (null2 < 1e-6 * cn2).any():
            raise _Doubt("a cone constraint nearly constant on the force family")
        cn = np.sqrt(cn2)
        sf = max(1.0, float(np.abs(lam0).max()))
        sc = np.maximum(1.0, np.abs(verts).max(axis=1))
        dist = np.abs(verts[:, None, :] - verts[None, :, :]).max(axis=2) / sc[:, None]
        if np.tril((dist > 1e-12) & (dist < DOUBT), k=-1).any():
            raise _Doubt("two vertices of the force family nearly equal")
        Vt = verts[~np.tril(dist <= 1e-12, k=-1).any(axis=1)]  # the first of each set of equal vertices
        lo, hi = Vt.min(axis=0), Vt.max(axis=0)
        # rays: the four-unknown assignments' null vectors lam = E u, u = minors / |columns|, either sign, inside
        # every cone
        E = self._Em[0] + self._Em[1] * np.concatenate([np.zeros(K), mu])[None, :, None]
        r = np.einsum("aij,aj->ai", E, self._minors / self._cn[self._cols4])
        r /= np.abs(r).max(axis=1)[:, None]
        R = np.concatenate([r, -r])
        free = np.abs(E).sum(axis=2) > 0.0  # the lam components each ray moves (the others stay 0)
        free = np.concatenate([free, free])
        gr = (R @ Cl.T) / cn
        gr = np.where(np.abs(gr) <= 1e-12, math.inf, gr)
        inside = (gr > -DOUBT).all(axis=1)
        if (inside & (gr < DOUBT).any(axis=1)).any():
            raise _Doubt("a ray of the force family on the boundary of a cone")
        if inside.any():
            comp = np.where(free[inside], R[inside], 0.0)
            if (free[inside] & (np.abs(comp) < DOUBT)).any():
                raise _Doubt("a force nearly constant along a ray")
            hi = np.where((comp > 0.0).any(axis=0), math.inf, hi)
            lo = np.where((comp < 0.0).any(axis=0), -math.inf, lo)
        lam_c = Vt.mean(axis=0)
        width = float((hi - lo).max())
        thr = GROUP_FACTOR * tol * sf
        if 0.5 * thr < width < 2.0 * thr:
            raise _Doubt("force family width near the threshold")
        return lam_c, ((lo, hi) if width > thr else None)


_ZERO = np.zeros((3, 1))
_ONE = np.ones(1)
_EYE = np.eye(3)
for _a in (_ZERO, _ONE, _EYE):
    _a.setflags(write=False)


def _inv3(A: list[list[float]]) -> list[list[float]]:
    """The inverse of a 3x3 matrix of plain floats by its adjugate (:class:`_Doubt` when its determinant is 0)."""
    (a, b, c), (d, e, f), (g, h, i) = A
    c0, c1, c2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c0 + b * c1 + c * c2
    if det == 0.0 or not math.isfinite(det):
        raise _Doubt("a singular 3x3 matrix")
    r = 1.0 / det
    return [[c0 * r, (c * h - b * i) * r, (b * f - c * e) * r],
            [c1 * r, (a * i - c * g) * r, (c * d - a * f) * r],
            [c2 * r, (b * g - a * h) * r, (a * e - b * d) * r]]


def _det3(u: Array, trip: Array) -> Array:
    """``det [u_i; u_j; u_k]`` for each index triple ``(i, j, k)`` of ``trip`` (T, 3): the triple products
    ``u_i . (u_j x u_k)`` of the rows of ``u`` (n, 3)."""
    a, b, c = u[trip[:, 0]].T, u[trip[:, 1]].T, u[trip[:, 2]].T
    return (a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))


def _inv3_batched(M: Array) -> Array:
    """The inverses of a stack of 3x3 matrices ``(n, 3, 3)`` by their adjugates (:class:`_Doubt` when a determinant
    is 0 or not finite: the reference then decides)."""
    a, b, c, d, e, f, g, h, i = M.reshape(-1, 9).T.copy()  # component-major: contiguous rows
    c0, c3, c6 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c0 + b * c3 + c * c6
    if not (np.isfinite(det).all() and (det != 0.0).all()):
        raise _Doubt("a singular regular system")
    r = 1.0 / det
    adj = np.stack([c0, c * h - b * i, b * f - c * e, c3, a * i - c * g, c * d - a * f,
                    c6, b * g - a * h, a * e - b * d], axis=1)
    return (adj * r[:, None]).reshape(-1, 3, 3)


def _damping_doubt(Bl: list[list[float]]) -> bool:
    """Whether the 3x3 ``Bl`` is not decisively what :func:`synth.model.damping.damping_defect` accepts (finite,
    symmetric to ``1e-12``, positive pivots); the reference then decides (or raises)."""
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = Bl
    big = max(abs(b00), abs(b01), abs(b02), abs(b10), abs(b11), abs(b12), abs(b20), abs(b21), abs(b22))
    if not math.isfinite(big) or max(abs(b01 - b10), abs(b02 - b20), abs(b12 - b21)) > 1e-13 * big:
        return True
    if not b00 > 0.0:
        return True
    l10, l20 = b01 / b00, b02 / b00
    d1 = b11 - l10 * b01
    return not (d1 > 0.0 and b22 - l20 * b02 - (b12 - l10 * b02) ** 2 / d1 > 0.0)


def predict_direct(state: ContactState, v_c: Any, *, tol: float = 1e-9) -> Prediction | None:
    """The prediction of :func:`synth.forward.predict` for three or four contacts, or ``None`` when the direct model
    cannot decide it as the reference would (then the reference runs)."""
    try:
        return DirectModel(state, tol=tol).predict(v_c)
    except (_Doubt, InputError, np.linalg.LinAlgError, FloatingPointError):
        return None
