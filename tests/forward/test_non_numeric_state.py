"""A contact state whose data are not numbers (``mu = None``, a damping entry that is a string) is an InputError
of the forward model naming what is wrong, never a TypeError; the fast path hands such states back."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import synth
from synth.errors import InputError
from synth.forward.fast import fallback_reason, predict_fast
from synth.io.problem_file import load_problem


@pytest.fixture(scope="module")
def state() -> synth.ContactState:
    return synth.contact_state(load_problem("problems/box-on-table.toml"))


V = np.array([1.0, 0.0, 0.0])


@pytest.mark.parametrize("mu", [None, "abc", object()], ids=["None", "str", "object"])
def test_a_friction_coefficient_that_is_not_a_number_is_an_input_error(state: synth.ContactState, mu: object) -> None:
    """``mu`` None, a non-numeric string or an object: predict raises InputError about the contact data; the fast
    path returns None and says why."""
    bad = dataclasses.replace(state, contacts=(dataclasses.replace(state.contacts[0], mu=mu),))
    assert predict_fast(bad, V) is None
    assert fallback_reason(bad, V) == "mu is not a number"
    with pytest.raises(InputError, match="contact data"):
        synth.predict(bad, V)


def test_a_damping_matrix_of_strings_is_an_input_error(state: synth.ContactState) -> None:
    """A damping matrix with a non-numeric entry: InputError naming the damping matrix; the fast path hands it back
    with its reason."""
    B = [["a", 0, 0], [0, 1, 0], [0, 0, 1]]
    bad = dataclasses.replace(state, damping=B)
    assert predict_fast(bad, V) is None
    assert fallback_reason(bad, V) == "damping is not an array of numbers"
    with pytest.raises(InputError, match="damping matrix must be a 3x3 array of numbers"):
        synth.predict(bad, V)
