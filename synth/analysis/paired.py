"""Paired comparison of two methods run on the same plants: the 2x2 table of outcomes and the exact McNemar test.

Every sample of a sweep draws one plant and runs every method in it, so the outcomes are paired. Only the
discordant samples carry evidence: ``b`` where only the first method succeeded, ``c`` where only the second did.
Under the hypothesis that the methods succeed equally often, ``b`` is binomial ``(b + c, 1/2)``; the exact two-sided
p-value is ``min(1, 2 P[X <= min(b, c)])``, ``X ~ Bin(b + c, 1/2)`` (1 when there are no discordant samples).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any


def mcnemar_exact(b: int, c: int) -> float:
    """Exact two-sided McNemar p-value of ``b`` and ``c`` discordant pairs."""
    if b < 0 or c < 0:
        raise ValueError(f"discordant counts must be >= 0, got {b}, {c}")
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    # P[X <= k] for X ~ Bin(n, 1/2), summed in logs (n may be large)
    tail = sum(math.exp(math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) - n * math.log(2.0))
               for i in range(k + 1))
    return min(1.0, 2.0 * tail)


def paired_counts(first: Mapping[int, int], second: Mapping[int, int], names: Sequence[str]) -> dict[str, Any]:
    """The paired table of two methods' outcomes (sample -> 0/1, the samples both have) and its McNemar p-value.

    Returns ``{"methods": [a, b], "n", "both", "only <a>", "only <b>", "neither", "mcnemar_p"}``.
    """
    a, b = names
    common = sorted(set(first) & set(second))
    pairs = Counter((int(first[i]), int(second[i])) for i in common)
    only_a, only_b = pairs[(1, 0)], pairs[(0, 1)]
    return {"methods": [a, b], "n": len(common), "both": pairs[(1, 1)], f"only {a}": only_a, f"only {b}": only_b,
            "neither": pairs[(0, 0)], "mcnemar_p": mcnemar_exact(only_a, only_b)}
