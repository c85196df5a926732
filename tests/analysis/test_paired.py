"""Paired statistics of a sweep: the 2x2 table of two methods on the same plants and the exact McNemar test."""

from __future__ import annotations

import math

import pytest
from scipy.stats import binomtest

from synth.analysis.paired import mcnemar_exact, paired_counts


@pytest.mark.parametrize(("b", "c"), [(1, 0), (5, 0), (3, 10), (10, 3), (26, 0), (50, 40), (200, 150), (7, 7)])
def test_mcnemar_equals_the_two_sided_binomial_test(b, c):
    """The exact McNemar p-value is scipy's two-sided binomial test of min(b, c) successes in b + c at 1/2."""
    assert mcnemar_exact(b, c) == pytest.approx(binomtest(min(b, c), b + c, 0.5).pvalue, rel=1e-12)


def test_mcnemar_small_cases_by_hand():
    """No discordant pair: p = 1; five discordant pairs all one way: p = 2 / 2^5; symmetric in b and c."""
    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(5, 0) == pytest.approx(2 / 32, rel=1e-15)
    assert mcnemar_exact(2, 9) == mcnemar_exact(9, 2)
    assert mcnemar_exact(1, 1) == 1.0
    with pytest.raises(ValueError):
        mcnemar_exact(-1, 2)


def test_paired_counts_of_a_table_made_by_hand():
    """Samples 0..9: the counts of each cell are those of the table, and only common samples count."""
    a = {0: 1, 1: 1, 2: 1, 3: 0, 4: 0, 5: 1, 6: 1, 7: 0, 8: 1, 9: 1, 10: 1}
    b = {0: 1, 1: 0, 2: 0, 3: 0, 4: 1, 5: 1, 6: 0, 7: 0, 8: 1, 9: 0}
    t = paired_counts(a, b, ("cf", "qp"))
    assert (t["n"], t["both"], t["only cf"], t["only qp"], t["neither"]) == (10, 3, 4, 1, 2)
    assert t["mcnemar_p"] == pytest.approx(binomtest(1, 5, 0.5).pvalue)
    assert math.isclose(t["mcnemar_p"], 0.375)
