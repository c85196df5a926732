"""synth's performance benchmark: every latency target of issue 13 in one table, met / not met.

Run ``python benchmarks/run.py`` (``--quick``: fewer repetitions, about 30 s; the default takes about a minute).
Each row is a median of single calls timed with ``time.perf_counter_ns`` (90th percentile beside it) and the CPU
time per call of the same calls (``time.process_time_ns`` over the whole block, divided by the calls: a CPU time
well below the wall time means the machine was busy with something else). The load average is printed before and
after. Every row says what its timed region contains:

- **from pose**: what a control loop pays each tick: a measured ``Pose`` in, the contact geometry at it built in
  the call (:meth:`synth.Controller.command`), then the command;
- **fresh state**: a contact state built before the call with no per-state data cached (as after a move): the
  forward model's own preparation is in the call, the geometry is not;
- **prepared**: the same state or QP every call (caches warm).

BLAS and OpenMP are pinned to one thread first, as the CLI and the sweep workers do (:mod:`synth.analysis.threads`;
synth's matrices are 3x3 to ~100x100). The cvxpy row needs cvxpy (``pip install -e '.[bench]'``) and is skipped,
with the reason, without it; it is posed once with parameters (DPP) and re-solved warm with the faster of OSQP and
Clarabel.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from synth.analysis.threads import pin_threads

pin_threads()

from synth import Controller, load_problem, make_problem
from synth.analysis.simulation import simulate
from synth.certify.scenarios import Scenario, perturb_state
from synth.commands.qp.backends import solve_qp
from synth.commands.qp.batch import ContactArrays, synthesize_many
from synth.commands.qp.build import build_command_qp, force_targets
from synth.commands.qp.nominal import build_nominal_qp_floats
from synth.commands.qp.tracking import _desired, _units
from synth.forward import predict
from synth.geometry.contact import ContactGeometry
from synth.geometry.desired import desired_modes, desired_velocity
from synth.geometry.state import ContactState, contact_state
from synth.model.problem import Pose


@dataclass
class Timing:
    """Median and p90 wall time and mean CPU time of single calls [us]."""

    med: float
    p90: float
    cpu: float


def timeit(f: Callable[[], object], n: int) -> Timing:
    """:class:`Timing` of ``n`` calls of ``f``, after ``max(3, n // 20)`` warm-up calls."""
    for _ in range(max(3, n // 20)):
        f()
    ts = []
    c0 = time.process_time_ns()
    for _ in range(n):
        t0 = time.perf_counter_ns()
        f()
        ts.append((time.perf_counter_ns() - t0) / 1e3)
    cpu = (time.process_time_ns() - c0) / 1e3 / n
    ts.sort()
    return Timing(statistics.median(ts), ts[int(0.9 * (len(ts) - 1))], cpu)


def load() -> str:
    """The 1, 5 and 15 minute load averages."""
    a, b, c = os.getloadavg()
    return f"{a:.2f}, {b:.2f}, {c:.2f}"


def fresh(state: ContactState) -> ContactState:
    """A copy of ``state`` with new contact objects and no cached per-state data, as after a move."""
    return replace(state, contacts=tuple(replace(g) for g in state.contacts))


def poses_near(pose: Pose, n: int, size: float, seed: int = 0) -> list[Pose]:
    """``n`` poses within ``1e-6 size`` of ``pose`` (a measured pose jitters: no call sees the previous one's)."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(-1e-6, 1e-6, (n, 3)) * np.array([size, size, 1.0 / max(size, 1e-300)])
    return [Pose(pose.x + a, pose.y + b, pose.phi + c) for a, b, c in d.tolist()]


class Cycle:
    """Call ``f`` on the items of ``xs`` in turn."""

    def __init__(self, f: Callable[[Any], object], xs: list[Any]) -> None:
        self.f, self.xs, self.i = f, xs, 0

    def __call__(self) -> object:
        """``f`` of the next item."""
        self.i = (self.i + 1) % len(self.xs)
        return self.f(self.xs[self.i])


def random_state(rng: np.random.Generator, k: int) -> ContactState:
    """``k`` type-B contacts with random normals, contact points and friction (``mu < 1.2``) and a random SPD
    damping: a generic state (no two normals parallel), as in the forward model's property tests."""
    rho = float(rng.uniform(0.3, 1.5))
    p = rng.normal(size=2)
    cs = []
    for _ in range(k):
        a = float(rng.uniform(0, 2 * math.pi))
        r = rng.normal(size=2) * rng.uniform(0.2, 2.0)
        cs.append(ContactGeometry("B", np.array([math.cos(a), math.sin(a)]), a, 0.0, 0.0, p - r, r, 0.5, 1.0, rho,
                                  float(rng.uniform(0, 1.2))))
    A = rng.normal(size=(3, 3))
    B = A @ A.T + rng.uniform(0.05, 1.0) * np.eye(3)
    return ContactState(tuple(cs), B, Pose(float(p[0]), float(p[1]), float(rng.uniform(-1, 1))), rho)


def _same(a: Any, b: Any) -> bool:
    """Whether two predictions have the same status and the same solutions' modes."""
    return a.status == b.status and sorted(tuple(s.modes) for s in a.solutions) == sorted(
        tuple(s.modes) for s in b.solutions)


def channel_state(k: int) -> ContactState:
    """A 2 x 1 box in a channel exactly its width, on the floor: ``k`` = 3 (both bottom corners on the floor, the
    top-left corner on the left wall) or 4 (and the top-right corner on the right wall) type-B contacts."""
    contacts = [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
                {"type": "B", "mobile_vertex": 1, "fixed": 0, "fixed_edge": 2},
                {"type": "B", "mobile_vertex": 3, "fixed": 1, "fixed_edge": 1},
                {"type": "B", "mobile_vertex": 2, "fixed": 2, "fixed_edge": 3}][:k]
    return contact_state(make_problem({
        "mu": 0.3, "mobile": {"vertices": [[-1, -0.5], [1, -0.5], [1, 0.5], [-1, 0.5]]},
        "fixed": [{"vertices": [[-5, -2], [5, -2], [5, -1], [-5, -1]]},
                  {"vertices": [[-5, -1], [-1, -1], [-1, 5], [-5, 5]]},
                  {"vertices": [[1, -1], [5, -1], [5, 5], [1, 5]]}],
        "start": {"x": 0, "y": -0.5, "phi": 0}, "goal": {"x": 0, "y": 2, "phi": 0}, "contacts": contacts}))


#: Commands for the forward-model rows: pushing down and sideways (sliding, sticking), lifting (separating),
#: turning.
COMMANDS = [np.array(v) for v in ([0.1, -1.0, 0.0], [1.0, -0.2, 0.1], [0.0, 1.0, 0.0], [-0.3, -1.0, 0.4],
                                  [0.5, 0.5, -0.5], [0.0, -1.0, 0.0])]


def main() -> None:  # noqa: C901
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    n = 400 if ap.parse_args().quick else 2000
    t_start = time.perf_counter()
    load0 = load()
    rows: list[tuple[str, str, Timing | None, str, bool | None, str]] = []

    def row(name: str, kind: str, t: Timing | None, target: str = "", met: bool | None = None,
            note: str = "") -> None:
        rows.append((name, kind, t, target, met, note))

    one = load_problem(ROOT / "problems" / "peg-at-chamfer.toml")
    two = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    P1 = poses_near(one.start, 64, one.size)
    P2 = poses_near(two.start, 64, two.size, seed=1)

    # --- closed form and nominal QP from a pose (Controller.command, forward check off) -------------------------
    base: dict[int, float] = {}
    for k, pr, poses in ((1, one, P1), (2, two, P2)):
        cf = Controller(pr, "closed-form")
        t = timeit(Cycle(lambda p, c=cf: c.command(p, predict=False), poses), n)
        base[k] = t.med
        lim = 15.0 if k == 1 else 20.0
        row(f"closed form, {k} contact{'s' * (k > 1)}", "from pose", t, f"<= {lim:g} us", t.med <= lim)
        tp = timeit(Cycle(lambda p, c=cf: c.command(p), poses), n)
        row(f"closed form, {k} contact{'s' * (k > 1)}, with the forward check (predict=True)", "from pose", tp,
            note="what a loop that checks every command pays")
    for k, pr, poses in ((1, one, P1), (2, two, P2)):
        qp = Controller(pr, "qp", robust=False)
        c = qp.command(pr.start, predict=False)
        kkt = max(c.solver.primal_residual, c.solver.dual_residual, abs(c.solver.duality_gap))
        t = timeit(Cycle(lambda p, c=qp: c.command(p, predict=False), poses), n)
        r = t.med / base[k]
        row(f"nominal QP, {k} contact{'s' * (k > 1)}, KKT-checked ({c.solver.name})", "from pose", t,
            f"<= 3x closed form: {r:.1f}x", r <= 3.0, f"KKT residual {kkt:.1e}")

    # --- robust QP, 2 contacts x 33 scenarios, outcome unique in every scenario ---------------------------------
    rob = Controller(two, "qp")
    c = rob.command(two.start)
    assert c.details["scenarios"] == 33 and c.predicted is not None and c.predicted.status == "unique", c.details
    t = timeit(Cycle(lambda p: rob.command(p), P2), max(20, n // 40))
    row(f"robust QP, 2 contacts x {c.details['scenarios']} scenarios, unique outcome checked", "from pose", t,
        "<= 300 us", t.med <= 300.0, f"set scale {c.details['set_scale']:g}")

    # --- the QP over 2 contacts x 4 scenarios, built and solved on fresh states ------------------------------------
    s2 = contact_state(two)
    c2 = two.command
    v_t = desired_velocity(s2.contacts, two.p1, two.p2, c2.speed)
    modes = desired_modes(s2.contacts, v_t)
    scen = [Scenario(0.15, (0.005, -0.005), (0.001, 0.0)), Scenario(0.4, (-0.005, 0.005), (0.0, -0.001)),
            Scenario(0.3, (0.005, 0.005), (-0.001, 0.001))]
    tg = force_targets(s2, modes, c2.push, c2.beta)

    def qp4(st: ContactState) -> object:
        st = fresh(st)  # no cached per-state data (a copy of a few us, in the timing)
        sts = [st] + [perturb_state(st, sc) for sc in scen]
        return solve_qp(build_command_qp(sts, modes, v_t, tg, push=c2.push, f_min=0.2 * tg))

    row("QP, 2 contacts x 4 scenarios: perturbed states, build, solve, KKT check", "fresh state",
        timeit(lambda: qp4(s2), n // 2))

    # --- the forward model --------------------------------------------------------------------------------------
    rng = np.random.default_rng(7)
    for k, lim in ((2, 30.0), (3, 300.0), (4, 1000.0)):
        cases = [("peg in hole" if k == 2 else "box in a channel", [s2] if k == 2 else [channel_state(k)])]
        if k > 2:
            cases.insert(0, ("generic: random normals, points, mu, SPD B", [random_state(rng, k) for _ in range(16)]))
        for what, sts in cases:
            pairs = [(st, v) for st in sts for v in COMMANDS]
            same = all(_same(predict(fresh(st), v), predict(fresh(st), v, method="reference")) for st, v in pairs)
            m = n if k == 2 else max(48, n // 10) if len(sts) > 1 else max(12, n // 100)

            def one_predict(sv: tuple[ContactState, np.ndarray]) -> object:
                return predict(fresh(sv[0]), sv[1])

            t = timeit(Cycle(one_predict, pairs), m)
            tf = timeit(Cycle(lambda sv: fresh(sv[0]), pairs), m)  # the copy itself, subtracted
            t = Timing(t.med - tf.med, t.p90 - tf.med, t.cpu - tf.cpu)
            statuses = ", ".join(sorted({predict(fresh(st), v).status for st, v in pairs}))
            row(f"predict, {k} contacts, {what} ({len(pairs)} cases: {statuses})", "fresh state", t,
                f"<= {lim:g} us", t.med <= lim,
                "same outcomes as the reference" if same else "DIFFERS FROM THE REFERENCE")

    # --- closed-loop steps --------------------------------------------------------------------------------------
    for name, pr, method in (("1 contact", one, "closed-form"), ("2 contacts", two, "closed-form"),
                             ("2 contacts", two, "qp")):
        ts, cs = [], []
        for _ in range(3 if n < 1000 else 8):
            t0, c0 = time.perf_counter_ns(), time.process_time_ns()
            res = simulate(pr, method, uncertainty=pr.uncertainty if method == "qp" else None)
            k = max(1, len(res.steps))
            ts.append((time.perf_counter_ns() - t0) / 1e3 / k)
            cs.append((time.process_time_ns() - c0) / 1e3 / k)
        ts.sort()
        label = "closed form" if method == "closed-form" else "robust QP"
        row(f"closed-loop step ({name}, {label}; {len(res.steps)} steps)", "from pose",
            Timing(statistics.median(ts), ts[-1], statistics.mean(cs)), note="contact detection, command, "
            "forward step, penetration")

    # --- the batch closed-form KKT point -----------------------------------------------------------------------
    N = 200_000
    rng = np.random.default_rng(0)
    ang = rng.uniform(-np.pi, np.pi, N)
    ca = ContactArrays(np.column_stack((np.cos(ang), np.sin(ang))), rng.normal(size=(N, 2)), np.full(N, 0.5),
                       np.full(N, 0.3), rng.normal(size=(N, 3)))
    p2 = ca.p1 + rng.normal(size=(N, 3))
    tb = timeit(lambda: synthesize_many(ca, p2, speed=1.0, push=0.5, damping=np.diag([1.0, 2.0, 0.5])), 3)
    row(f"batch synthesize_many: the nominal QP's closed-form KKT point, no solver ({1e6 / (tb.med / N):,.0f}/s)",
        "prepared arrays", Timing(tb.med / N, tb.p90 / N, tb.cpu / N), note=f"{N:,} one-contact situations per call")

    # --- cvxpy, posed once with parameters, re-solved warm ------------------------------------------------------
    cvx_rows(row, one, P1, n)

    # --- start-up ----------------------------------------------------------------------------------------------
    ts = []
    for _ in range(5):
        t0 = time.perf_counter_ns()
        subprocess.run([sys.executable, "-m", "synth", "--help"], capture_output=True, check=True)
        ts.append((time.perf_counter_ns() - t0) / 1e3)
    ts.sort()
    row("start-up: python -m synth --help", "new process", Timing(ts[2], ts[-1], float("nan")), "<= 300000 us",
        ts[2] <= 3e5)
    code = ("import time, numpy; t = time.perf_counter(); from synth.analysis.threads import pin_threads; "
            "pin_threads(); print((time.perf_counter() - t) * 1e6)")
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    us = sorted(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                     env=env, cwd=ROOT).stdout) for _ in range(3))
    row("first-call overhead: pinning BLAS threads (threadpoolctl import + limit)", "new process",
        Timing(us[1], us[-1], float("nan")), "<= 500000 us", us[1] <= 5e5)

    print(f"synth benchmark ({'quick' if n < 1000 else 'full'}), load average before: {load0}; "
          f"BLAS threads pinned to 1")
    print(f"{'operation':86s} {'state':15s} {'median us':>10s} {'p90 us':>10s} {'cpu us':>9s}  target")
    for name, kind, t, target, met, note in rows:
        mark = "" if met is None else ("met" if met else "NOT MET")
        if t is None:
            print(f"{name:86s} {kind:15s} {'skipped':>10s}  {note}")
            continue
        tgt = f"{target}: {mark}" if target else ""
        extra = f"  ({note})" if note else ""
        print(f"{name:86s} {kind:15s} {t.med:10.2f} {t.p90:10.2f} {t.cpu:9.2f}  {tgt}{extra}")
    print(f"load average after: {load()}; run time {time.perf_counter() - t_start:.0f} s")


def cvx_rows(row: Callable[..., None], one: Any, poses: list[Pose], n: int) -> None:
    """The nominal 1-contact QP in cvxpy (parameters, warm re-solves) against synth's solve of the same QP."""
    try:
        import cvxpy as cp
    except ImportError:
        row("cvxpy baseline", "-", None, note="skipped: cvxpy is not installed (pip install -e '.[bench]')")
        return
    ctl = Controller(one, "qp", robust=False)
    cmd = one.command

    def qp_at(p: Pose) -> Any:
        st = ctl.state(p)
        v_tt, modes = _desired(st, one.p2, cmd.speed, one.tol)
        b, v = _units(st, cmd.speed, cmd.push)
        Wn = tuple((r[0] * b, r[1] * b, r[2] * b) for r in st.W_rows)
        return build_nominal_qp_floats(st, modes, tuple(x / v for x in v_tt), push=cmd.push / v, W_rows=Wn)

    qps = [qp_at(p) for p in poses]
    q0 = qps[0]
    x = cp.Variable(q0.n)
    Lp, qq = cp.Parameter((q0.n, q0.n)), cp.Parameter(q0.n)
    Gp, hp = cp.Parameter(q0.G.shape), cp.Parameter(q0.G.shape[0])
    Ap, bp = cp.Parameter(q0.A.shape), cp.Parameter(q0.A.shape[0])
    cons = [Gp @ x <= hp] + ([Ap @ x == bp] if q0.A.shape[0] else [])
    prob = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(Lp @ x) + qq @ x), cons)
    assert prob.is_dpp()

    def set_values(qp: Any) -> None:
        w, U = np.linalg.eigh(0.5 * (qp.P + qp.P.T))
        Lp.value = (U * np.sqrt(np.clip(w, 0.0, None))).T  # L^T L = P
        qq.value, Gp.value, hp.value = qp.q, qp.G, qp.h
        if qp.A.shape[0]:
            Ap.value, bp.value = qp.A, qp.b

    best: tuple[float, str, Timing] | None = None
    for solver in ("OSQP", "CLARABEL"):
        if solver not in cp.installed_solvers():
            continue
        opts: dict[str, Any] = {"eps_abs": 1e-7, "eps_rel": 1e-7} if solver == "OSQP" else {}

        def solve(qp: Any, solver: str = solver, opts: dict[str, Any] = opts) -> np.ndarray:
            set_values(qp)
            prob.solve(solver=solver, warm_start=True, **opts)
            return np.asarray(x.value)

        xs = solve(q0)
        xq, _ = solve_qp(q0)
        assert xq is not None and np.allclose(xs[:3], xq[:3], atol=1e-4), (solver, xs, xq)
        t = timeit(Cycle(solve, qps), max(30, n // 20))
        if best is None or t.med < best[0]:
            best = (t.med, solver, t)
    assert best is not None
    ts = timeit(Cycle(lambda qp: solve_qp(qp), qps), n)
    tcf = timeit(Cycle(lambda p: ctl.command(p, predict=False), poses), n)
    row(f"cvxpy ({best[1]}, the faster of OSQP / Clarabel): nominal QP, 1 contact, DPP, warm re-solve",
        "prepared QP", best[2], note="parameter update + solve")
    row("synth: the same QPs solved (daqp, KKT-checked)", "prepared QP", ts,
        note=f"{best[0] / ts.med:.0f}x faster than cvxpy")
    row("synth: nominal QP, 1 contact, geometry + QP + solve + KKT check", "from pose", tcf,
        note=f"{best[0] / tcf.med:.0f}x faster than cvxpy's solve alone")


if __name__ == "__main__":
    main()
