"""The statistics the experiments report: Wilson intervals of a success rate, Newcombe's interval of
a difference of two rates, the exact one-sided McNemar test of "A succeeds more often than B" on paired
trials and Cohen's h. Plain functions of counts; scipy is imported inside."""
from __future__ import annotations

import math

Z95 = 1.959963984540054  # the two-sided 95 % normal quantile


def _count(name: str, value: int, upper: int | None = None) -> int:
    if isinstance(value, bool) or int(value) != value or value < 0 or (upper is not None and value > upper):
        bound = f" and <= {upper}" if upper is not None else ""
        raise ValueError(f"{name} must be a whole number >= 0{bound}, got {value!r}")
    return int(value)


def wilson(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """(low, high) Wilson score interval of successes / trials (95 % by default); (0, 1) for no trials."""
    n = _count("trials", trials)
    k = _count("successes", successes, n)
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def difference(k1: int, n1: int, k2: int, n2: int) -> tuple[float, float, float]:
    """(p1 - p2, low, high): the difference of two independent rates with Newcombe's hybrid score
    95 % interval (from the two Wilson intervals)."""
    l1, u1 = wilson(k1, n1)
    l2, u2 = wilson(k2, n2)
    p1, p2 = (k1 / n1 if n1 else 0.0), (k2 / n2 if n2 else 0.0)
    d = p1 - p2
    return d, d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2), d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)


def mcnemar_greater(a_only: int, b_only: int) -> float:
    """One-sided exact McNemar p value of "A succeeds more often than B" on paired trials: a_only
    trials succeeded with A and failed with B, b_only the reverse (1.0 without discordant pairs)."""
    from scipy.stats import binomtest

    a, b = _count("a_only", a_only), _count("b_only", b_only)
    if a + b == 0:
        return 1.0
    return float(binomtest(a, a + b, 0.5, alternative="greater").pvalue)


def cohens_h(p1: float, p2: float) -> float:
    """Cohen's h, the effect size of two proportions: 2 asin(sqrt p1) - 2 asin(sqrt p2)
    (0.2 small, 0.5 medium, 0.8 large)."""
    return 2 * math.asin(math.sqrt(p1)) - 2 * math.asin(math.sqrt(p2))
