"""Whether a sliding contact's reaction presses it: the threshold of check_presses and check_pair_presses, and the
commands' refusal on both sides of the exact friction coefficient where pressing stops."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from synth import IllPosedError, make_problem
from synth.commands.closed_form import closed_form_command
from synth.commands.qp.build import check_pair_presses, check_presses
from synth.commands.result import PRESS_TOL
from synth.commands.synthesize import synthesize


@pytest.mark.parametrize("scale", [1.0, 1e-3, 1e6])
def test_one_contact_is_pressed_only_above_the_relative_tolerance(scale):
    """check_presses refuses n'^T B^-1 d at or below PRESS_TOL |n'| |B^-1 d| (zero, slightly negative, just
    under the threshold) and accepts it just above."""
    for n_W_d in (0.0, -1e-9 * scale, -1e-4 * scale, 0.5 * PRESS_TOL * scale, PRESS_TOL * scale):
        with pytest.raises(IllPosedError, match="contact 3: sliding slide- is ill-posed"):
            check_presses(3, "slide-", n_W_d, scale)
    for n_W_d in (2 * PRESS_TOL * scale, 0.5 * scale):
        check_presses(3, "slide-", n_W_d, scale)


def _pair(M):
    """Two contacts with n'_0 = x, n'_1 = y and B^-1 d_j such that n'_i . B^-1 d_j = M[i][j]."""
    contacts = [SimpleNamespace(scalars=SimpleNamespace(n_prime=(1.0, 0.0, 0.0))),
                SimpleNamespace(scalars=SimpleNamespace(n_prime=(0.0, 1.0, 0.0)))]
    Wds = [(M[0][0], M[1][0], 0.0), (M[0][1], M[1][1], 0.0)]
    return contacts, Wds


@pytest.mark.parametrize(("M", "refused"), [
    ([[-1.0, -0.5], [-0.2, -1.0]], True),      # nothing presses either contact
    ([[0.0, 0.0], [0.0, -1.0]], True),         # zero does not press
    ([[-1.0, -1.0], [-1.0, 1e-14]], True),     # below the relative tolerance
    ([[-1.0, -1.0], [-1.0, 1e-9]], False),     # one entry presses: some split can be unique
    ([[0.5, -1.0], [-1.0, -1.0]], False),
    ([[-1.0, 0.3], [-1.0, -1.0]], False),
    ([[-1.0, -1.0], [0.3, -1.0]], False),
    ([[1.0, 1.0], [1.0, 1.0]], False),
])
def test_a_pair_is_refused_only_when_no_entry_of_its_mode_matrix_presses(M, refused):
    """check_pair_presses refuses two sliding contacts exactly when every n'_i^T B^-1 d_j <= PRESS_TOL scale."""
    contacts, Wds = _pair(M)
    if refused:
        with pytest.raises(IllPosedError, match="ill-posed as a pair"):
            check_pair_presses(contacts, [(0.0, 0.0, 0.0)] * 2, Wds)
    else:
        check_pair_presses(contacts, [(0.0, 0.0, 0.0)] * 2, Wds)


# A rod standing on one corner of a table, reference point far above: r = (1, 3), n = (0, 1), rho = 0.1, so
# n' = (0, 1, -10) and v_f = (1, 0, 30). Sliding toward -x (slide-) reacts along d = n' + mu v_f, and with
# B = b I the contact is pressed iff n' . d = 101 - 300 mu > 0: exactly below mu* = 101/300.
MU_STAR = 101 / 300


def _rod(mu: float):
    return make_problem({
        "mu": mu, "rho": 0.1,
        "mobile": {"vertices": [[-1.0, -3.0], [0.6, -2.8], [0.6, 1.0], [-1.2, 1.0]]},
        "fixed": [{"vertices": [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]}],
        "start": {"x": 0.0, "y": 3.0, "phi": 0.0}, "goal": {"x": -1.0, "y": 3.0, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2}]})


@pytest.mark.parametrize("method", ["closed-form", "nominal", "robust"])
def test_commands_refuse_sliding_exactly_where_the_reaction_stops_pressing(method):
    """Just below mu* = 101/300 (n' . d = +1e-7) the sliding command exists and slides; just above it
    (n' . d = -1e-7) it is refused as ill-posed, by the closed form and by the QP."""

    def make(mu):
        pr = _rod(mu)
        if method == "closed-form":
            return closed_form_command(pr)
        return synthesize(pr, nominal=method == "nominal")

    ok = make(MU_STAR * (1 - 1e-9))
    assert ok.desired_modes == ("slide-",)
    with pytest.raises(IllPosedError, match="ill-posed"):
        make(MU_STAR * (1 + 1e-9))
