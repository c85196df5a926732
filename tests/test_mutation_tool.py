"""The mutation tool's score table (tools/mutation.py) never shows a score it has not measured."""

from __future__ import annotations

from collections import Counter

import pytest

from tools.mutation import Score, print_table


def _score(**counts: int) -> Score:
    return Score("synth/x.py", Counter({k.replace("_", " "): v for k, v in counts.items()}))


def test_a_module_with_no_mutant_run_has_no_score_and_fails(capsys: pytest.CaptureFixture[str]) -> None:
    """303 mutants not run: no score (not 100 %), marked incomplete, and the check fails."""
    s = _score(not_run=303)
    assert s.score is None and not s.complete
    assert print_table([s], 90.0) is False
    row = capsys.readouterr().out.splitlines()[2]
    assert row.split()[-2:] == ["-", "(incomplete)"] and "100.0%" not in row


def test_a_partly_run_module_fails_even_above_the_threshold(capsys: pytest.CaptureFixture[str]) -> None:
    """Killed 10 of 10 judged with 5 not run: its score covers the judged ones, and the check still fails."""
    assert print_table([_score(killed=10, not_run=5)], 90.0) is False
    assert "(incomplete)" in capsys.readouterr().out


@pytest.mark.parametrize(("killed", "survived", "passes"), [(9, 1, True), (89, 11, False), (0, 0, True)])
def test_the_threshold_is_inclusive_and_equivalents_do_not_count(killed: int, survived: int, passes: bool,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """9 of 10 is 90 % and passes; 89 of 100 fails; a module whose every mutant is equivalent passes without a score;
    equivalent mutants are in neither side of the ratio."""
    s = _score(killed=killed, survived=survived, equivalent=7)
    assert s.complete
    assert print_table([s], 90.0) is passes
    out = capsys.readouterr().out
    assert (f"{100.0 * killed / (killed + survived):6.1f}%" if killed + survived else "-") in out


def test_a_module_without_mutants_is_marked_so_and_does_not_fail(capsys: pytest.CaptureFixture[str]) -> None:
    """A module of which mutmut made no mutant (its results file exists and is empty) has no score and is marked
    '(no mutants)'; a module whose results file is missing counts as not run."""
    assert print_table([_score()], 90.0) is True
    assert capsys.readouterr().out.splitlines()[2].endswith("(no mutants)")
