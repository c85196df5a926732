"""The wedging test of the robust QP (``-B v_t`` inside the combined friction cone: every command that slides at
``v_t`` can also jam), against an independent linear program and the cone's growth with friction."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

from synth import load_problem
from synth.commands.qp.tracking import _jam_inevitable
from synth.geometry.desired import desired_velocity
from synth.geometry.state import ContactState, contact_state

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "peg-in-hole-wedging-mu1.toml"
MUS = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.5, 2.0, 4.0]


def _state(mu: float) -> tuple[ContactState, np.ndarray]:
    pr = load_problem(PROBLEM)
    st = contact_state(pr)
    st = replace(st, contacts=tuple(replace(g, mu=mu) for g in st.contacts))
    return st, desired_velocity(st.contacts, pr.p1, pr.p2, pr.command.speed)


def _in_cone_by_lp(st: ContactState, v_t: np.ndarray) -> bool:
    """Whether ``G x = -B v_t`` has a solution ``x >= 0`` (HiGHS' simplex: feasibility only)."""
    G = np.array([g.n_prime + s * g.mu * g.v_f for g in st.contacts for s in (1.0, -1.0)]).T
    t = -(st.damping @ v_t)
    res = linprog(np.zeros(G.shape[1]), A_eq=G, b_eq=t, bounds=(0, None), method="highs")
    return bool(res.status == 0)


def test_wedging_test_agrees_with_a_linear_program_at_every_friction() -> None:
    got = [_jam_inevitable(*_state(mu)) for mu in MUS]
    assert got == [_in_cone_by_lp(*_state(mu)) for mu in MUS]
    assert any(got) and not all(got)  # the scan crosses the switch


def test_wedging_once_inevitable_stays_so_with_more_friction() -> None:
    got = [_jam_inevitable(*_state(mu)) for mu in MUS]
    first = got.index(True)
    assert all(got[first:]) and not any(got[:first])
