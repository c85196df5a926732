"""Contact states and reference computations shared by the forward-model tests (not a test module)."""

from __future__ import annotations

import itertools
import math
import tomllib
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from synth import make_problem
from synth._types import Array
from synth.geometry.contact import ContactGeometry, basic_contact
from synth.geometry.state import ContactState, contact_state
from synth.model.polygon import Polygon
from synth.model.problem import Pose

ROOT = Path(__file__).resolve().parents[2]


BOX_FILE = ROOT / "problems" / "box-on-table.toml"


def box_state(mu: float = 0.3, damping: Any = 1.0) -> ContactState:
    """The box of problems/box-on-table.toml (two type-B contacts on the table), friction ``mu``, damping
    ``B = damping I`` (or the 3x3 ``damping``) set on the state (so that the forward model can be tried beyond the
    problem file's ranges)."""
    data = tomllib.loads(BOX_FILE.read_text())
    data["mu"] = mu
    for c in data["contacts"]:
        c.pop("mu", None)
    st = contact_state(make_problem(data))
    B = np.asarray(damping, dtype=float)
    return replace(st, damping=B * np.eye(3) if B.ndim == 0 else B)


def wedge_state(mu: float, phi: float = 0.2, a: float = 1.0, c: float = 0.5) -> ContactState:
    """A 2a x 2c block tilted by ``phi`` between two vertical walls, touching both (two type-B contacts).

    Its top-left corner is on the left wall, its bottom-right corner on the right wall. The line
    between the contact points makes ``atan(0.27)`` with the walls' normals: the block can wedge
    (self-lock) for ``mu`` above about 0.27.
    """
    xr = a * math.cos(phi) + c * math.sin(phi)
    return contact_state(make_problem({
        "mu": mu, "mobile": {"vertices": [[-a, -c], [a, -c], [a, c], [-a, c]]},
        "fixed": [{"vertices": [[-5, -5], [-xr, -5], [-xr, 5], [-5, 5]]},
                  {"vertices": [[xr, -5], [5, -5], [5, 5], [xr, 5]]}],
        "start": {"x": 0, "y": 0, "phi": phi}, "goal": {"x": 0, "y": -1, "phi": phi},
        "contacts": [{"type": "B", "mobile_vertex": 3, "fixed": 0, "fixed_edge": 1},
                     {"type": "B", "mobile_vertex": 1, "fixed": 1, "fixed_edge": 3}]}))


def lever_state(mu: float) -> ContactState:
    """A triangle touching a table with a vertex far from its reference point (``r = (-3, 3)``, ``rho = 1``).

    ``n' = (0, 1, 3)``, ``v_f = (1, 0, 3)``: ``n'.(n' - mu v_f) = 10 - 9 mu`` is negative for
    ``mu > 10/9`` and zero at ``mu = 10/9`` (with ``B = I``).
    """
    return contact_state(make_problem({
        "mu": mu, "rho": 1.0, "mobile": {"vertices": [[3, -3], [4, -2], [2, -2]]},
        "fixed": [{"vertices": [[-10, -4], [10, -4], [10, -3], [-10, -3]]}],
        "start": {"x": 0, "y": 0, "phi": 0}, "goal": {"x": 1, "y": 0, "phi": 0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]}))


def random_spd(rng: np.random.Generator) -> Array:
    A = rng.normal(size=(3, 3))
    return A @ A.T + rng.uniform(0.05, 1.0) * np.eye(3)


def random_state(rng: np.random.Generator, K: int, mu_max: float = 1.2, spd: bool = True) -> ContactState:
    """``K`` contacts with random normals, contact points and friction, and a random SPD damping."""
    rho = float(rng.uniform(0.3, 1.5))
    p = np.array(rng.normal(size=2))
    cs = []
    for _ in range(K):
        a = float(rng.uniform(0, 2 * math.pi))
        n = np.array([math.cos(a), math.sin(a)])
        r = rng.normal(size=2) * rng.uniform(0.2, 2.0)
        cs.append(ContactGeometry("B", n, a, 0.0, 0.0, p - r, r, 0.5, 1.0, rho, float(rng.uniform(0, mu_max))))
    B = random_spd(rng) if spd else float(rng.uniform(0.2, 3.0)) * np.eye(3)
    return ContactState(tuple(cs), B, Pose(float(p[0]), float(p[1]), float(rng.uniform(-1, 1))), rho)


def channel_state(rng: np.random.Generator, K: int) -> ContactState:
    """A ``2a x 2c`` box on the floor of a channel: both bottom corners on the floor (parallel normals, equal friction
    vectors when the box is level), then a corner on the left wall and (``K = 4``) one on the right wall (antiparallel
    normals): statically indeterminate. Drawn at random: the box's size, position and tilt (level half of the time),
    which corners touch the walls (top or bottom), the walls' tilt (exactly vertical half of the time), one ``mu``
    for all contacts or one each (sometimes 0), and scalar or SPD damping."""
    a, c = float(rng.uniform(0.4, 1.5)), float(rng.uniform(0.2, 1.0))
    p = rng.normal(size=2)
    phi = 0.0 if rng.random() < 0.5 else float(rng.uniform(-0.05, 0.05))
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    up = rng.random() < 0.5
    corners = [(-a, -c), (a, -c), (-a, c if up else -c), (a, c if up else -c)]
    tilt = [0.0, 0.0] if rng.random() < 0.5 else [float(x) for x in rng.uniform(-0.05, 0.05, size=2)]
    angles = [math.pi / 2, math.pi / 2, tilt[0], math.pi + tilt[1]]
    mus = np.full(4, float(rng.uniform(0.0, 1.0))) if rng.random() < 0.5 else rng.uniform(0.0, 1.0, size=4)
    if rng.random() < 0.1:
        mus[:] = 0.0
    rho = math.sqrt((a * a + c * c) / 3.0) * float(rng.uniform(0.8, 1.25))
    cs = []
    for k in range(K):
        n = np.array([math.cos(angles[k]), math.sin(angles[k])])
        pt = p + rot @ np.array(corners[k])
        cs.append(ContactGeometry("B", n, angles[k], float(n @ pt), 0.0, pt, p - pt, 0.5, 1.0, rho, float(mus[k])))
    B = random_spd(rng) if rng.random() < 0.5 else float(rng.uniform(0.2, 3.0)) * np.eye(3)
    return ContactState(tuple(cs), B, Pose(float(p[0]), float(p[1]), phi), rho)


def degenerate_state(rng: np.random.Generator, K: int) -> ContactState:
    """A ``K``-contact state with a degeneracy drawn at random: two contacts with parallel or antiparallel normals
    (the same or opposite angle), two coincident contact points, every mu = 0, a contact with a zero lever arm
    (its point on the reference point), or all of them on one line (a flat face on a table); the other data
    random."""
    rho = float(rng.uniform(0.3, 1.5))
    p = np.array(rng.normal(size=2))
    ang = rng.uniform(0, 2 * math.pi, size=K)
    arm = rng.normal(size=(K, 2)) * rng.uniform(0.2, 2.0, size=(K, 1))
    mu = rng.uniform(0, 1.2, size=K)
    kind = int(rng.integers(6))
    i, j = (int(x) for x in rng.choice(K, size=2, replace=False))
    if kind == 0:
        ang[j] = ang[i]
    elif kind == 1:
        ang[j] = ang[i] + math.pi
    elif kind == 2:
        arm[j] = arm[i]
    elif kind == 3:
        mu[:] = 0.0
    elif kind == 4:
        arm[i] = 0.0
    else:
        ang[:] = math.pi / 2
        arm[:, 1] = arm[0, 1]
    cs = []
    for k in range(K):
        n = np.array([math.cos(ang[k]), math.sin(ang[k])])
        cs.append(ContactGeometry("B", n, float(ang[k]), 0.0, 0.0, p - arm[k], arm[k].copy(), 0.5, 1.0, rho,
                                  float(mu[k])))
    B = random_spd(rng) if rng.random() < 0.7 else float(rng.uniform(0.2, 3.0)) * np.eye(3)
    return ContactState(tuple(cs), B, Pose(float(p[0]), float(p[1]), 0.0), rho)


def polygon_state(rng: np.random.Generator, K: int) -> ContactState:
    """``K`` basic contacts (types A and B) built by ``basic_contact`` from random convex polygons."""
    def ngon(m: int, center: Array) -> Polygon:
        ang = np.sort(rng.uniform(0, 2 * math.pi, size=m))
        rad = rng.uniform(0.5, 1.5, size=m)
        return Polygon(center + np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1))

    mobile = ngon(int(rng.integers(3, 7)), rng.normal(size=2) * 0.3)
    pose = Pose(*(float(x) for x in rng.normal(size=3)))
    rho = math.sqrt(float(np.mean(np.sum(mobile.vertices**2, axis=1))))
    cs = []
    for _ in range(K):
        fixed = ngon(int(rng.integers(3, 6)), rng.normal(size=2) * 2)
        kind = "A" if rng.random() < 0.5 else "B"
        mi, fi = int(rng.integers(mobile.n)), int(rng.integers(fixed.n))
        cs.append(basic_contact(mobile, fixed, kind, mi, fi, pose, rho, float(rng.uniform(0, 1.0))))
    return ContactState(tuple(cs), random_spd(rng), pose, rho)


def boxed_ranges(c0: Array, Cn: Array, obj0: Array, objd: Array) -> tuple[Array, Array] | None:
    """Ranges of ``obj0 + objd y`` over ``{c0 + Cn y >= 0}``: boxed optima, ``+-inf`` when they grow with the box."""
    vs, vl = boxed_vertices(c0, Cn, M_SMALL), boxed_vertices(c0, Cn, M_LARGE)
    if vs.shape[0] == 0:
        assert vl.shape[0] == 0, "the small box misses a non-empty polyhedron"
        return None
    lo, hi = obj0.copy(), obj0.copy()
    for j in range(obj0.shape[0]):
        fs, fl = vs @ objd[j], vl @ objd[j]
        hi[j] = math.inf if fl.max() > fs.max() + 1.0 else obj0[j] + fs.max()
        lo[j] = -math.inf if fl.min() < fs.min() - 1.0 else obj0[j] + fs.min()
    return lo, hi


#: Boxes of the brute-force reference: every minimal face of the integer polyhedra below meets the
#: first (Cramer and Hadamard: |y_i| <= (4 sqrt(d))^d < 1e4 for d <= 4, entries in [-4, 4]); an
#: unbounded end grows between the two.
M_SMALL, M_LARGE = 1e4, 1e6


def boxed_vertices(c0: Array, Cn: Array, M: float) -> Array:
    """Every vertex of ``{y : c0 + Cn y >= 0, |y_i| <= M}``: the feasible solutions of all square subsystems."""
    m, d = Cn.shape
    A = np.vstack([Cn, np.eye(d), -np.eye(d)])
    b = np.concatenate([c0, np.full(2 * d, M)])
    rows = np.array(list(itertools.combinations(range(m + 2 * d), d)))
    S = A[rows]
    ok = np.abs(np.linalg.det(S)) > 1e-9 * np.prod(np.linalg.norm(S, axis=2), axis=1)
    Y = np.linalg.solve(S[ok], -b[rows[ok]][:, :, None])[:, :, 0]
    feas = np.all(b + Y @ A.T >= -1e-9 * np.maximum(1.0, np.max(np.abs(Y), axis=1))[:, None], axis=1)
    return Y[feas]


def assert_same_prediction(got: Any, ref: Any, state: ContactState, v_c: Array, rtol: float = 1e-9) -> None:
    """``got`` is ``ref``: the same status and the same solutions in the same order (modes and flags exactly; v_o,
    speeds, forces, ranges to ``rtol`` of the command's and the forces' scales)."""

    def close(a: Any, b: Any, scale: float) -> bool:
        if a is None or b is None:
            return a is None and b is None
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        with np.errstate(invalid="ignore"):
            return a.shape == b.shape and bool(np.all((a == b) | (np.abs(a - b) <= rtol * scale)))

    assert got.status == ref.status, (got.status, ref.status)
    assert len(got.solutions) == len(ref.solutions)
    sv = float(np.linalg.norm(v_c))
    beta = float(np.max(np.diag(np.asarray(state.damping))))
    for a, b in zip(got.solutions, ref.solutions, strict=True):
        assert a.modes == b.modes and a.indeterminate == b.indeterminate, (a.modes, b.modes)
        for name in ("v_o", "normal_speed", "sliding_speed", "v_o_range"):
            assert close(getattr(a, name), getattr(b, name), sv), name
        finite = [x for x in (b.lam_n_range, b.lam_t_range) if x is not None]
        sf = max([beta * sv, float(np.max(np.abs(b.lam_n))), float(np.max(np.abs(b.lam_t)))]
                 + [float(np.max(np.abs(np.where(np.isfinite(r), r, 0.0)))) for r in finite])
        for name in ("lam_n", "lam_t", "reaction", "lam_n_range", "lam_t_range"):
            assert close(getattr(a, name), getattr(b, name), sf), name


def states(rng: np.random.Generator, n: int, K: int) -> Iterator[ContactState]:
    """Random ``K``-contact states: random normals and lever arms (SPD or scalar damping), random polygons."""
    for i in range(n):
        kind = i % 3
        if kind == 0:
            yield random_state(rng, K, mu_max=1.5)
        elif kind == 1:
            yield polygon_state(rng, K)
        else:
            yield random_state(rng, K, mu_max=1.5, spd=False)


def commands(state: ContactState, rng: np.random.Generator) -> Iterator[Array]:
    """Random commands (of random size), commands pushing into each contact, on a friction cone's edge, and jamming
    ones (``-B^-1`` of a positive combination of the normals)."""
    B = np.asarray(state.damping)
    N, F, mu = state.N, state.F, state.mu
    K = N.shape[1]
    yield rng.normal(size=3) * 10.0 ** rng.uniform(-2, 2)
    yield rng.normal(size=3)
    k = int(rng.integers(K))
    n = N[:, k]
    v = rng.normal(size=3)
    yield v - (n @ v) / (n @ n) * n - rng.uniform(0.1, 2.0) * n
    yield -np.linalg.solve(B, n + rng.choice([-1.0, 1.0]) * mu[k] * F[:, k])
    yield -np.linalg.solve(B, N @ rng.uniform(0.1, 1.0, size=K))


def distinct(vs: list[Array], tol: float) -> list[Array]:
    """The vectors of ``vs`` that differ from every earlier one by more than ``tol`` (max norm)."""
    out: list[Array] = []
    for v in vs:
        if not any(float(np.max(np.abs(v - w))) <= tol for w in out):
            out.append(v)
    return out


def assert_finds_the_lcp_solutions(pred: Any, lcp: list[tuple[Array, Array, Array]], tol: float, ft: float) -> None:
    """Each ``(v_o, lam_n, lam_t)`` of the LCP enumeration is exactly one solution of ``pred`` (velocity within
    ``tol``), whose forces are the LCP's (within ``ft``), or contain them in their ranges for a force family."""
    for v, ln, lt in lcp:
        match = [s for s in pred.solutions if float(np.max(np.abs(s.v_o - v))) <= tol]
        assert len(match) == 1
        s = match[0]
        if s.indeterminate:
            assert s.lam_n_range is not None and s.lam_t_range is not None
            assert np.all(s.lam_n_range[:, 0] - ft <= ln) and np.all(ln <= s.lam_n_range[:, 1] + ft)
            assert np.all(s.lam_t_range[:, 0] - ft <= lt) and np.all(lt <= s.lam_t_range[:, 1] + ft)
        else:
            np.testing.assert_allclose(s.lam_n, ln, atol=ft)
            np.testing.assert_allclose(s.lam_t, lt, atol=ft)
