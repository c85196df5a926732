"""The reference forward model: :class:`ForwardModel`, every mode assignment of a contact state solved exactly.

See :mod:`synth.forward` for the method. The model is prepared once per contact state (every assignment's linear
system solved for a symbolic command), so that a prediction is one matrix product and vectorized sign checks;
statically indeterminate forces and velocity families are ranged exactly (:mod:`synth.forward.polytope`).
:func:`forward_model` keeps the model of the last state it saw.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from synth._types import Array
from synth.errors import InputError
from synth.forward.assignments import _cone_rows, _Family, _output_rows, _same_family, _tables
from synth.forward.overflow import (
    _FLOAT_MAX,
    _GUARD,
    _PRESCALE_MAX,
    _PRESCALE_MIN,
    _checked,
    _largest_finite,
    _Overflow,
    _scaled,
)
from synth.forward.polytope import _polytope
from synth.forward.results import GROUP_FACTOR, MAX_CONTACTS, SEP, SLIDE_NEG, SLIDE_POS, STICK, Prediction, Solution
from synth.forward.row_rank import rank_from_rows
from synth.forward.validate import _as_velocity, _check_tol
from synth.geometry.state import ContactState
from synth.model.damping import damping_defect

#: The float64 machine epsilon (rounding of a regular assignment's solve: about ``_EPS`` times its condition).
_EPS = float(np.finfo(float).eps)


class ForwardModel:
    """The forward model of one contact state, prepared for many commands.

    Construction validates the state and solves, once, the linear system of every mode
    assignment for a symbolic command: velocity, forces and every equality and sign test of
    every assignment become rows of one matrix, linear in the (scaled) command. :meth:`predict`
    is then one matrix product and one comparison, plus an interval or a small polytope when forces are
    indeterminate. :func:`predict` keeps the model of the last state it saw.

    Parameters
    ----------
    state : ContactState
        ``K <= 4`` active contacts and the damping ``B`` (3x3, symmetric positive definite).
    tol : float
        Relative tolerance of every comparison (scaled to ``|v_c| = 1``, ``max(diag B) = 1``).

    Raises
    ------
    InputError
        More than four contacts, a damping matrix that is not 3x3 finite symmetric positive
        definite, or contact data that are not finite numbers (e.g. ``mu = None``).
    """

    #: The statically indeterminate assignments whose force families :meth:`_prepared_family` prepares on demand.
    _lazy_fam: frozenset[int] = frozenset()

    def __init__(self, state: ContactState, *, tol: float = 1e-9) -> None:
        self.tol = tol = _check_tol(tol)
        K = len(state.contacts)
        if K > MAX_CONTACTS:
            raise InputError(f"the forward model handles at most {MAX_CONTACTS} contacts, this state has {K}")
        try:
            B = np.asarray(state.damping, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"the damping matrix must be a 3x3 array of numbers, got {state.damping!r}") from exc
        defect = damping_defect(B)
        if defect is not None:
            raise InputError(f"the damping matrix {defect}; B must be symmetric positive definite, got "
                             f"{B.tolist() if B.size <= 9 else B.shape}")
        Bl = B.tolist()
        self.K = K
        self.B = B
        self._Bl = Bl
        self.beta = beta = max(Bl[0][0], Bl[1][1], Bl[2][2])
        self.Bh = Bh = B / beta
        try:
            N = np.asarray(state.N, dtype=float).reshape(3, K)
            F = np.asarray(state.F, dtype=float).reshape(3, K)
            mu = np.asarray(state.mu, dtype=float).reshape(K)
        except (TypeError, ValueError) as exc:
            raise InputError(f"the contact data (n', v_f, mu) of each contact must be numbers: {exc}") from exc
        if not (np.all(np.isfinite(N)) and np.all(np.isfinite(F)) and np.all(np.isfinite(mu))):
            raise InputError("the contact data (n', v_f, mu) must be finite")
        if np.any(mu < 0):
            raise InputError(f"friction coefficients must be >= 0, got {mu.tolist()}")
        self.N, self.F, self.mu = N, F, mu
        if K == 0:
            return
        Wh = np.linalg.inv(Bh)
        self.nhat = nhat = N / np.linalg.norm(N, axis=0)
        self.fhat = fhat = F / np.linalg.norm(F, axis=0)
        codes, used, colidx, size, sgn, pair, t_reg, t_sing, t_fam = _tables(K)
        self.codes = codes
        self._codes = [tuple(r) for r in codes.tolist()]
        nm, D = used.shape
        # Universal constraint rows (n'_k, v_f_k) and force columns (n'_k, v_f_k, n'_k -+ mu v_f_k),
        # normalized: every entry of M is then bounded by |B^-1|, and singularity is judged
        # against that natural scale (a 1x1 "n'^T B^-1 e = 0" is singular too).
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
        w = float(np.max(np.abs(Wh).sum(axis=0)))  # |B^-1|_1 (scaled)
        M = np.where(pair, Gram[:, colidx].transpose(1, 0, 2), 0.0)
        ar = np.arange(D)
        M[:, ar, ar] += (~used) * w
        # Invert every assignment: batched for those that can be regular (<= 3 velocity
        # constraints), SVD (pseudo-inverse and null space) for the (near-)singular ones.
        Pinv = np.zeros((nm, D, D))
        ok = np.zeros(nm, dtype=bool)
        ri = np.flatnonzero(size <= 3)
        kappa = np.zeros(nm)  # |M^-1|_1 w (or w / S_min): the condition of each regular assignment
        try:
            inv = np.linalg.inv(M[ri])
            kap = np.abs(inv).sum(axis=1).max(axis=1) * w
            good = kap * tol < 0.1
            Pinv[ri[good]] = inv[good]
            ok[ri[good]] = True
            kappa[ri[good]] = kap[good]
        except np.linalg.LinAlgError:
            pass
        self.null: dict[int, Array] = {}
        VEL = WC[:, colidx].transpose(1, 0, 2) * used[:, None, :]
        singular = np.zeros(nm, dtype=bool)
        vunique = np.ones(nm, dtype=bool)
        bad = np.flatnonzero(~ok)
        # assignments of separating and sticking contacts are judged on their rows (row_rank), the others on M
        by_rows = np.all((codes == SEP) | (codes == STICK), axis=1)[bad]
        from_rows = rank_from_rows(tol, bad[by_rows], used, Rall, Wh, VEL, singular, vunique, self.null)
        bad = bad[~by_rows]
        if bad.size:
            # one batched SVD (LAPACK's routine on each matrix in turn: the same factors as one call per matrix)
            Us, Ss, Vts = np.linalg.svd(M[bad])
            ranks = (Ss > tol * w).sum(axis=1)
            for r in sorted(set(ranks.tolist())):  # the pseudo-inverses of the same rank in one batch
                g = np.flatnonzero(ranks == r)
                Vg, Ug = Vts[g], Us[g]
                Pinv[bad[g]] = Vg[:, :r].transpose(0, 2, 1) @ (Ug[:, :, :r].transpose(0, 2, 1) / Ss[g, :r, None])
                if r < D:
                    # the velocity along each null vector: a family of velocities where it is not ~0
                    vnull = np.abs(VEL[bad[g]] @ Vg[:, r:].transpose(0, 2, 1)).max(axis=(1, 2))
                    vmax = np.maximum(1.0, np.abs(VEL[bad[g]]).max(axis=(1, 2)))
                    vunique[bad[g]] = vnull <= GROUP_FACTOR * tol * vmax
                    singular[bad[g]] = True
                else:
                    kappa[bad[g]] = w / Ss[g, D - 1]  # regular, though past the batched inverse's limit
            for i, Vt, r in zip(bad.tolist(), Vts, ranks.tolist(), strict=True):
                if r < D:
                    self.null[i] = Vt[r:].T
        Q = -Pinv @ (Rall[None, :, :] * used[:, :, None])
        for i, (Qi, _) in from_rows.items():
            Q[i] = Qi
        # Forces from the normalized variables: lam_n_k = z_2k / |c_2k|, lam_t_k = z_2k+1 / |v_f_k|
        # (sticking) or sgn mu lam_n_k (sliding).
        inv_c = 1.0 / cnorm[colidx]
        P = np.zeros((nm, 2 * K, D))
        kk = np.arange(K)
        P[:, kk, 2 * kk] = used[:, 0::2] * inv_c[:, 0::2]
        P[:, K + kk, 2 * kk + 1] = used[:, 1::2] * inv_c[:, 1::2]
        P[:, K + kk, 2 * kk] = sgn * mu * inv_c[:, 0::2]
        self.Q, self.VEL, self.P = Q, VEL, P
        self.regular = (~singular).tolist()
        vfam = singular & ~vunique
        self.vfam = vfam.tolist()
        # Everything as rows linear in the scaled command vh: X = [Vmap; Lmap] with v_o = Vmap vh,
        # lam = Lmap vh; then every output and test row is a fixed combination A @ X.
        X = np.concatenate([VEL, P], axis=1) @ Q
        X[:, 0, 0] += 1.0
        X[:, 1, 1] += 1.0
        X[:, 2, 2] += 1.0
        for i, (_, Vi) in from_rows.items():
            X[i, :3] = Vi  # the velocity map from the rows' space alone (no division by their singular values)
        A, nl, o = _output_rows(K, N, F, nhat, fhat, mu, Bh)
        Big = A @ X
        Big[:, nl:nl + 3] -= Bh
        self.nphys = nl + 3 + 2 * K  # rows with a physical meaning (then unit speeds, then tests)
        self.nout = o
        tests = np.where(vfam[:, None], t_fam, np.where(singular[:, None], t_sing, t_reg))
        Big[:, o:] *= tests[:, :, None]
        scale = np.maximum(1.0, np.abs(Big[:, o:]).sum(axis=2))
        # A regular assignment's own equalities (gap = 0, sticking slip = 0) hold by construction, so they are judged
        # at its solve's rounding, max(tol, 10 eps kappa) (tol below kappa ~ 4.5e5; docs/testing.md, D3).
        sep, stick, no = codes == SEP, codes == STICK, np.zeros(codes.shape, dtype=bool)
        eq = np.stack([~sep, ~sep, stick, stick, no, no, no], axis=2).reshape(nm, 7 * K) & ~singular[:, None]
        loose = np.maximum(tol, 10.0 * _EPS * kappa)[:, None]
        self.thr = -np.where(eq, loose, tol) * scale
        self.Big = Big
        self.phys = np.concatenate([np.ones(3), np.full(2 * K + 3, beta), np.ones(2 * K)])
        # Statically indeterminate assignments (unique velocity): their force families' constraints, prepared when
        # first needed (:meth:`_prepared_family`).
        self.fam: dict[int, tuple[Array, Array, Array]] = {}
        self._lazy_fam = frozenset(j for j in self.null if vunique[j])

    # ---------------------------------------------------------------------------------------

    def predict(self, v_c: Any) -> Prediction:
        """Every quasi-static motion for the commanded velocity ``v_c``.

        Parameters
        ----------
        v_c : array_like (3,)
            Commanded velocity ``(v_x, v_y, v_q)`` [length/s], finite.

        Returns
        -------
        Prediction

        Raises
        ------
        InputError
            ``v_c`` is not three finite numbers, or the result is not representable in floating
            point (a velocity or force beyond ``1.8e308``).

        Notes
        -----
        The model is positively homogeneous: ``v_c -> c v_c`` (``c > 0``) scales every velocity
        and force by ``c``. A command with ``max |v_c|`` outside ``[2^-500, 2^500]`` is scaled by
        a power of two first and the results scaled back, both exact, so that ``|v_c|^2`` neither
        overflows nor underflows: the result is that of the command ``v_c`` exactly when it is
        representable.
        """
        v = _as_velocity(v_c)
        vx, vy, vq = v.tolist()
        m = max(abs(vx), abs(vy), abs(vq))
        e = 0 if m == 0.0 or _PRESCALE_MIN <= m <= _PRESCALE_MAX else math.frexp(m)[1]
        try:
            if e or m * self.beta > _GUARD:  # an overflow is possible: detected and reported, not warned
                with np.errstate(over="ignore", invalid="ignore"):
                    pred = self._predict(np.ldexp(v, -e) if e else v)
                    return _scaled(pred, e) if e else _checked(pred)
            return _checked(self._predict(v))
        except _Overflow as exc:
            raise InputError(
                f"the predicted {exc.args[0]} for v_c = {v.tolist()} is not representable: it exceeds the largest "
                f"float 1.8e308 (|v_c|_inf = {m:.3g}, max diag(B) = {self.beta:.3g}); scale the command or the "
                "damping down") from None

    def _predict(self, v: Array) -> Prediction:
        """:meth:`predict` for a command with ``max |v|`` in ``[2^-500, 2^500]`` (or zero)."""
        vx, vy, vq = v.tolist()
        s = math.sqrt(vx * vx + vy * vy + vq * vq)
        if s == 0.0:
            s = 1.0
        K, tol = self.K, self.tol
        if K == 0:
            z = np.zeros(0)
            free = Solution(v.copy(), (), z, z.copy(), np.zeros(3), normal_speed=z.copy(), sliding_speed=z.copy())
            return Prediction("unique", (free,))
        vh = v / s
        Y = self.Big @ vh
        nout = self.nout
        idx = np.flatnonzero(np.all(Y[:, nout:] >= self.thr, axis=1)).tolist()
        families: list[_Family] = []
        # Candidates: (velocity list, output row, mode index, exact, implied modes).
        cands: list[tuple[list[float], Array | None, int, bool, tuple[int, ...]]] = []
        g0 = 3 + 2 * K + 3 + 2 * K
        for i in idx:
            if self.vfam[i]:
                fam = self._velocity_family(i, vh)
                if isinstance(fam, _Family):
                    families.append(fam)
                elif fam is not None:
                    Vl = fam.tolist()
                    cands.append((Vl, None, -1, False, self._implied(Vl, fam @ self.nhat, fam @ self.fhat)))
                continue
            y = Y[i, :nout]
            yl = y.tolist()
            Vl = yl[:3]
            cls = self._implied(Vl, yl[g0:g0 + K], yl[g0 + K:g0 + 2 * K])
            cands.append((Vl, y, i, self.regular[i] and cls == self._codes[i], cls))

        groups: list[list[tuple[list[float], Array | None, int, bool, tuple[int, ...]]]] = []
        for c in cands:
            Vl = c[0]
            g_tol = GROUP_FACTOR * tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
            for members in groups:
                Wl = members[0][0]
                if abs(Wl[0] - Vl[0]) <= g_tol and abs(Wl[1] - Vl[1]) <= g_tol and abs(Wl[2] - Vl[2]) <= g_tol:
                    members.append(c)
                    break
            else:
                groups.append([c])

        sols: list[Solution] = []
        for members in groups:
            sol = self._group_solution(members, vh, s, v)
            if sol is None:
                continue
            if families and any(self._in_family(f, sol.v_o / s) for f in families):
                continue
            sols.append(sol)
        fam_sols: list[Solution] = []
        for f in families:
            fs = self._solution(f.v, f.lam, (f.lo[3:], f.hi[3:]), (f.lo[:3], f.hi[:3]), s, v)
            if any(_same_family(fs, o) for o in fam_sols):
                continue
            fam_sols.append(fs)
        all_sols = tuple(sols + fam_sols)
        if not all_sols:
            status = "none"
        elif len(all_sols) == 1 and not fam_sols:
            status = "unique"
        else:
            status = "ambiguous"
        return Prediction(status, all_sols)

    # ---------------------------------------------------------------------------------------

    def _implied(self, V: list[float], gap: Any, slip: Any) -> tuple[int, ...]:
        """Mode of each contact implied by a (scaled) velocity alone; ``stick`` stands for the
        whole cone (touching without slip)."""
        tv = self.tol * max(1.0, abs(V[0]), abs(V[1]), abs(V[2]))
        out = []
        for g, sl in zip(gap, slip, strict=True):
            if g > tv:
                out.append(SEP)
            elif abs(sl) <= tv:
                out.append(STICK)
            else:
                out.append(SLIDE_POS if sl > 0 else SLIDE_NEG)
        return tuple(out)

    def _group_solution(self, members: list[tuple[list[float], Array | None, int, bool, tuple[int, ...]]],
                        vh: Array, s: float, v: Array) -> Solution | None:
        """The solution of a group of candidates sharing one velocity, or ``None``.

        A regular assignment whose modes are exactly those implied by its velocity has unique
        forces. A statically indeterminate one whose modes are those implied has its force
        family prepared. Otherwise the forces admissible at the group's velocity are computed.
        A regular member passed every test itself, so a group with one always has a solution.
        """
        K = self.K
        for _, y, _, ex, _ in members:
            if ex and y is not None:
                return self._solution_row(y, s, v)
        regular = [m for m in members if m[2] >= 0 and self.regular[m[2]]]
        for Vl, y, i, _, cls in members:
            if i < 0 or y is None or cls != self._codes[i] or (pf := self._prepared_family(i)) is None:
                continue
            # The implied modes are this assignment's: its prepared family is F(V).
            Cl, Ld, CLd = pf
            lam0 = y[3:3 + 2 * K]
            ff = self._family_forces(Cl @ lam0, CLd, lam0, Ld)
            if ff is not None:
                return self._solution(np.array(Vl), ff[0], ff[1], None, s, v)
            break
        else:
            Vl = (regular or members)[0][0]
            V = np.array(Vl)
            fv = self._force_family(V, vh)
            if fv is not None:
                return self._solution(V, fv[0], fv[1], None, s, v)
        if regular and regular[0][1] is not None:  # valid by its own tests (tolerance corner)
            return self._solution_row(regular[0][1], s, v)
        return None

    def _prepared_family(self, j: int) -> tuple[Array, Array, Array] | None:
        """The force family of the statically indeterminate assignment ``j`` (``None`` for any other), as
        ``(Cl, Ld, Cl Ld)``: ``lam = lam0 + Ld y`` (``Ld = P_j N_j``, ``N_j`` the null space of its system) subject to
        ``Cl lam >= 0``, the cone rows of its touching contacts (``lam_n_k >= 0``, and ``mu_k lam_n_k -+ lam_t_k >= 0``
        when sticking), in contact order."""
        f = self.fam.get(j)
        if f is None and j in self._lazy_fam:
            K, mu = self.K, self.mu
            rows = [r for k, ck in enumerate(self._codes[j]) if ck != SEP
                    for r in ((3 * k, 3 * k + 1, 3 * k + 2) if ck == STICK else (3 * k,))]
            Cl = _cone_rows(K, mu)[rows]
            Ld = self.P[j] @ self.null[j]
            self.fam[j] = f = (Cl, Ld, Cl @ Ld)
        return f

    def _family_forces(self, c0: Array, Cn: Array, lam0: Array,
                       Ld: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        """Representative forces and their ranges over ``{lam0 + Ld y : c0 + Cn y >= 0}`` (scaled)."""
        sf = max(1.0, float(np.max(np.abs(lam0))))
        res = _polytope(c0, Cn, lam0, Ld, np.full(c0.shape[0], self.tol * sf))
        if res is None:
            return None
        lo, hi, yv = res
        lam = lam0 + Ld @ yv
        width = float(np.max(hi - lo)) if lo.size else 0.0
        if width > GROUP_FACTOR * self.tol * sf:
            return lam, (lo, hi)
        return lam, None

    def _force_family(self, V: Array, vh: Array) -> tuple[Array, tuple[Array, Array] | None] | None:
        """Every contact force compatible with Coulomb's law at velocity ``V`` (scaled units).

        Each contact's admissible set follows from ``V``: separating -> zero; sliding -> the cone
        edge opposing the slip; touching without slip -> the whole cone. The balance
        ``G lam = B (V - v_c)`` restricted to those sets is solved; a null space gives a family.

        Returns
        -------
        (lam, ranges) or None
            ``lam`` (2K,) ``[lam_n, lam_t]``; ``ranges = (lo, hi)`` (each (2K,)) when the family
            is more than a point, else ``None``; ``None`` when no admissible force balances.
        """
        K, tol = self.K, self.tol
        cls = self._implied(V.tolist(), (V @ self.nhat).tolist(), (V @ self.fhat).tolist())
        cols: list[Array] = []
        prow: list[tuple[int, int, float]] = []  # (lam index, variable, coefficient)
        m = 0
        for k, ck in enumerate(cls):
            if ck == SEP:
                continue
            if ck == STICK:
                cols += [self.N[:, k], self.F[:, k]]
                prow += [(k, m, 1.0), (K + k, m + 1, 1.0)]
                m += 2
            else:
                sg = -1.0 if ck == SLIDE_POS else 1.0
                cols.append(self.N[:, k] + sg * self.mu[k] * self.F[:, k])
                prow += [(k, m, 1.0), (K + k, m, sg * self.mu[k])]
                m += 1
        g = self.Bh @ (V - vh)
        gs = max(1.0, float(np.linalg.norm(g)))
        if m == 0:
            if float(np.linalg.norm(g)) <= 10 * tol * gs:
                return np.zeros(2 * K), None
            return None
        H = np.stack(cols, axis=1)
        hn = np.linalg.norm(H, axis=0)
        U, S, Vt = np.linalg.svd(H / hn)
        r = int(np.sum(S > tol * max(1.0, float(S[0]))))
        z0 = Vt[:r].T @ ((U[:, :r].T @ g) / S[:r]) / hn
        if float(np.linalg.norm(H @ z0 - g)) > 10 * tol * gs:
            return None
        Nn = Vt[r:].T / hn[:, None]
        P = np.zeros((2 * K, m))
        for li, var, coef in prow:
            P[li, var] += coef
        Cl: list[Array] = []
        for k, ck in enumerate(cls):
            if ck == SEP:
                continue
            e = np.zeros(2 * K)
            e[k] = 1.0
            Cl.append(e)
            if ck == STICK:
                for sg in (-1.0, 1.0):
                    e = np.zeros(2 * K)
                    e[k], e[K + k] = self.mu[k], sg
                    Cl.append(e)
        C = np.array(Cl)
        lam0, Ld = P @ z0, P @ Nn
        return self._family_forces(C @ lam0, C @ Ld, lam0, Ld)

    def _velocity_family(self, i: int, vh: Array) -> _Family | Array | None:
        """The solution polytope of a singular assignment whose velocity is not unique.

        Returns a :class:`_Family`, or the single velocity when the polytope pins it, or ``None``.
        """
        K, tol = self.K, self.tol
        code = self._codes[i]
        Nn = self.null[i]
        z0 = self.Q[i] @ vh
        VEL, P = self.VEL[i], self.P[i]
        v0, Vd = vh + VEL @ z0, VEL @ Nn
        l0, Ld = P @ z0, P @ Nn
        sv = max(1.0, float(np.max(np.abs(v0))))
        sf = max(1.0, float(np.max(np.abs(l0))))
        c0: list[float] = []
        rows: list[Array] = []
        slack: list[float] = []

        def add(a: float, row: Array, t: float) -> None:
            c0.append(a)
            rows.append(row)
            slack.append(t)

        for k, ck in enumerate(code):
            nk, fk = self.nhat[:, k], self.fhat[:, k]
            if ck == SEP:
                add(float(nk @ v0), nk @ Vd, tol * sv)
                continue
            add(float(l0[k]), Ld[k], tol * sf)
            if ck == STICK:
                mk = float(self.mu[k])
                add(mk * l0[k] - l0[K + k], mk * Ld[k] - Ld[K + k], tol * sf)
                add(mk * l0[k] + l0[K + k], mk * Ld[k] + Ld[K + k], tol * sf)
            elif ck == SLIDE_POS:
                add(float(fk @ v0), fk @ Vd, tol * sv)
            else:
                add(-float(fk @ v0), -(fk @ Vd), tol * sv)
        c0a, Cn, sl = np.array(c0), np.array(rows).reshape(len(rows), Nn.shape[1]), np.array(slack)
        res = _polytope(c0a, Cn, np.concatenate([v0, l0]), np.vstack([Vd, Ld]), sl)
        if res is None:
            return None
        lo, hi, y = res
        vv, ll = v0 + Vd @ y, l0 + Ld @ y
        if float(np.max(hi[:3] - lo[:3])) <= GROUP_FACTOR * tol * sv:
            return vv
        return _Family(i, vv, ll, lo, hi, c0a, Cn, sl, v0, Vd)

    def _in_family(self, f: _Family, V: Array) -> bool:
        """Whether scaled velocity ``V`` belongs to the velocity family ``f``."""
        t = GROUP_FACTOR * self.tol * max(1.0, float(np.max(np.abs(V))))
        d = V - f.v0
        # |v0 + Vd y - V| <= t:  (Vd y - d >= -t) and (d - Vd y >= -t)
        c0 = np.concatenate([f.c0, -d, d])
        Cn = np.vstack([f.Cn, f.Vd, -f.Vd])
        sl = np.concatenate([f.slack, np.full(6, t)])
        return _polytope(c0, Cn, np.zeros(0), np.zeros((0, Cn.shape[1])), sl) is not None

    def _labels(self, lam_n: list[float], tf: float, slip: list[float], tv: float) -> tuple[str, ...]:
        return tuple("separate" if ln <= tf else "stick" if abs(sl) <= tv else "slide+" if sl > 0 else "slide-"
                     for ln, sl in zip(lam_n, slip, strict=True))

    def _residual(self, v: Array, v_o: Array, reaction: Array) -> float:
        Bl = self._Bl
        d = (v - v_o).tolist()
        r = reaction.tolist()
        return math.hypot(*(Bl[i][0] * d[0] + Bl[i][1] * d[1] + Bl[i][2] * d[2] + r[i] for i in range(3)))

    def _solution_row(self, y: Array, s: float, v: Array) -> Solution:
        """A :class:`Solution` from a regular assignment's output row (unique forces)."""
        K, tol = self.K, self.tol
        ph = (y[:self.nphys] * s) * self.phys  # in this order: s beta may overflow where the forces do not
        yl = y.tolist()
        Vl, lam = yl[:3], yl[3:3 + 2 * K]
        g0 = 3 + 2 * K + 3 + 2 * K
        tv = tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
        tf = tol * max(1.0, max(abs(x) for x in lam))
        modes = self._labels(lam[:K], tf, yl[g0 + K:g0 + 2 * K], tv)
        v_o, reaction = ph[:3], ph[3 + 2 * K:6 + 2 * K]
        # The reaction is -B (v_c - v_o) by construction; report the balance residual of the forces.
        lam_n, lam_t = ph[3:3 + K], ph[3 + K:3 + 2 * K]
        reaction = self.N @ lam_n + self.F @ lam_t
        return Solution(v_o, modes, lam_n, lam_t, reaction, False, None, None, None,
                        ph[6 + 2 * K:6 + 3 * K], ph[6 + 3 * K:6 + 4 * K], self._residual(v, v_o, reaction))

    def _solution(self, V: Array, lam: Array, rng: tuple[Array, Array] | None, vrng: tuple[Array, Array] | None,
                  s: float, v: Array) -> Solution:
        """A :class:`Solution` in physical units from scaled velocity and forces."""
        K, tol = self.K, self.tol
        beta = self.beta
        v_o = V * s
        ln, lt = (lam[:K] * s) * beta, (lam[K:] * s) * beta  # s beta may overflow where the forces do not
        reaction = self.N @ ln + self.F @ lt
        Vl, ll = V.tolist(), lam.tolist()
        tv = tol * max(1.0, abs(Vl[0]), abs(Vl[1]), abs(Vl[2]))
        tf = tol * max([1.0] + [abs(x) for x in ll])
        modes = self._labels(ll[:K], tf, (V @ self.fhat).tolist(), tv)
        lam_n_range = lam_t_range = v_o_range = None
        if rng is not None:
            lo, hi = rng
            if _largest_finite(lo, hi) * s * beta > _FLOAT_MAX:
                raise _Overflow("range of the contact forces")
            lam_n_range = (np.column_stack([lo[:K], hi[:K]]) * s) * beta
            lam_t_range = (np.column_stack([lo[K:], hi[K:]]) * s) * beta
        if vrng is not None:
            if _largest_finite(*vrng) * s > _FLOAT_MAX:
                raise _Overflow("range of v_o")
            v_o_range = np.column_stack(vrng) * s
        return Solution(v_o, modes, ln, lt, reaction, rng is not None or vrng is not None, lam_n_range, lam_t_range,
                        v_o_range, self.N.T @ v_o, self.F.T @ v_o, self._residual(v, v_o, reaction))




_last: list[Any] = [None, None, None, None]  # weakref(state), tol, damping bytes, model


def forward_model(state: ContactState, *, tol: float = 1e-9) -> ForwardModel:
    """The :class:`ForwardModel` of ``state``, reused when ``state`` is the last one seen.

    States are treated as immutable (they are frozen dataclasses); the damping matrix is
    compared by value as a safeguard.
    """
    ref, t, bb, model = _last
    damping = np.asarray(state.damping)
    key = damping.tobytes()
    if ref is not None and ref() is state and t == tol and bb == key:
        return model
    model = ForwardModel(state, tol=tol)
    try:
        _last[:] = [weakref.ref(state), tol, key, model]
    except TypeError:  # not weak-referenceable: do not cache
        pass
    return model
