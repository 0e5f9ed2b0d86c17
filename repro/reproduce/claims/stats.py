"""The tests behind the claims: one-sided comparisons, power, detectable differences.

A verdict that rests on *not* finding a difference (a tie in a ranking, a
paper value inside our interval) is only as good as the run's power to find
one: where that power is below `TARGET_POWER` for the effect the paper
reports, the claim is `underpowered`, not decided.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

from scipy import stats

ALPHA = 0.05  # every test's level
TARGET_POWER = 0.8
ROW_TOLERANCE = 0.05
"""A rate 5 points off the paper's must be detected with TARGET_POWER before
"the paper's value lies inside our interval" counts as reproduced."""
DEFAULT_EFFECT = 0.10
"""The difference a ranking must be able to detect where the paper gives none."""

_NORMAL = NormalDist()

FISHER = "one-sided Fisher exact test"
RANKING_TEST = (
    f"{FISHER} against each competitor at α = {ALPHA} (all must reject: an "
    "intersection-union test, no multiplicity correction); power by the normal "
    "approximation of the one-sided two-proportion test at the paper's rates"
)


def z_quantile(p: float) -> float:
    return _NORMAL.inv_cdf(p)


def two_proportion_z(p1: float, p2: float, n1: int, n2: int) -> float:
    """Pooled two-proportion z statistic (0 when both rates are 0 or 1)."""
    pooled = (p1 * n1 + p2 * n2) / (n1 + n2)
    se = math.sqrt(pooled * (1 - pooled) * (1 / n1 + 1 / n2))
    return 0.0 if se == 0 else (p1 - p2) / se


@dataclass(frozen=True)
class Count:
    """k events in n trials."""

    k: int
    n: int

    @property
    def rate(self) -> float:
        return self.k / self.n if self.n else math.nan


def fisher_one_sided(a: Count, b: Count, *, lower: bool) -> float:
    """p-value of H1: a's rate is below (lower) or above b's (Fisher exact)."""
    if a.n == 0 or b.n == 0:
        return 1.0
    table = [[a.k, a.n - a.k], [b.k, b.n - b.k]]
    alternative = "less" if lower else "greater"
    return float(stats.fisher_exact(table, alternative=alternative).pvalue)


def binomial_one_sided(a: Count, p0: float, *, lower: bool) -> float:
    """p-value of H1: a's rate is below (lower) or above p0 (exact binomial)."""
    if a.n == 0:
        return 1.0
    alternative = "less" if lower else "greater"
    return float(stats.binomtest(a.k, a.n, p0, alternative=alternative).pvalue)


def power_one_sided(
    p1: float, p2: float, n1: int, n2: int, *, lower: bool, alpha: float = ALPHA
) -> float:
    """Power of the one-sided two-proportion test of "p1 below (lower) p2"
    at true rates p1, p2 (normal approximation); alpha when there is no effect."""
    delta = (p2 - p1) if lower else (p1 - p2)
    if n1 < 1 or n2 < 1 or delta <= 0:
        return alpha
    pooled = (p1 * n1 + p2 * n2) / (n1 + n2)
    se0 = math.sqrt(pooled * (1 - pooled) * (1 / n1 + 1 / n2))
    se1 = math.sqrt(p1 * (1 - p1) / n1 + p2 * (1 - p2) / n2)
    if se1 == 0:
        return 1.0
    return _NORMAL.cdf((delta - z_quantile(1 - alpha) * se0) / se1)


def power_binomial(p0: float, p1: float, n: int, alpha: float = ALPHA) -> float:
    """Power of the one-sided test of a rate against p0 when it is really p1."""
    if n < 1 or p1 == p0:
        return alpha
    se0 = math.sqrt(p0 * (1 - p0) / n)
    se1 = math.sqrt(p1 * (1 - p1) / n)
    if se1 == 0:
        return 1.0
    return _NORMAL.cdf((abs(p1 - p0) - z_quantile(1 - alpha) * se0) / se1)


def detectable_difference(
    p0: float, n: int, *, alpha: float = ALPHA, power: float = TARGET_POWER
) -> float:
    """The smallest deviation from a rate p0 that a two-sided level-alpha test
    on n trials detects with `power`, in the harder of the two directions
    (normal approximation). A direction in which no deviation within [0, 1] is
    detectable counts with all its room (p0 or 1 - p0): the rate cannot be
    further off than that that way."""
    if n < 1:
        return 1.0
    z_a, z_b = z_quantile(1 - alpha / 2), z_quantile(power)
    se0 = math.sqrt(p0 * (1 - p0) / n)

    def margin(d: float, sign: int) -> float:
        p1 = p0 + sign * d
        return d - z_a * se0 - z_b * math.sqrt(max(p1 * (1 - p1), 0.0) / n)

    worst = 0.0
    for sign, room in ((1, 1 - p0), (-1, p0)):
        if room <= 0:
            continue
        if margin(room, sign) < 0:
            worst = max(worst, room)
            continue
        low, high = 0.0, room
        for _ in range(60):
            mid = (low + high) / 2
            low, high = (low, mid) if margin(mid, sign) >= 0 else (mid, high)
        worst = max(worst, high)
    return worst


@dataclass(frozen=True)
class Comparison:
    """The named method against one competitor on one rate."""

    competitor: str
    target: Count
    other: Count
    p_value: float  # the target is better (one-sided Fisher)
    p_reverse: float  # the competitor is better
    power: float  # to detect `effect` at these sizes
    effect: tuple[float, float]  # (target, competitor) rates the power assumes

    @property
    def verdict(self) -> str:
        """ "better", "not better" or "underpowered"."""
        if self.p_value < ALPHA:
            return "better"
        if self.p_reverse < ALPHA or self.power >= TARGET_POWER:
            return "not better"
        return "underpowered"

    def describe(self, quantity: str) -> str:
        return (
            f"vs {self.competitor} {self.target.k}/{self.target.n} against "
            f"{self.other.k}/{self.other.n}: p = {self.p_value:.3g}, power "
            f"{self.power:.2f} at {100 * self.effect[0]:.1f}% vs "
            f"{100 * self.effect[1]:.1f}% ({self.verdict})"
        )


@dataclass(frozen=True)
class Ranking:
    """Is the named method strictly best on one rate, competitor by competitor?"""

    target: str
    quantity: str
    lower: bool  # True: "lowest" is best
    comparisons: tuple[Comparison, ...]

    @property
    def status(self) -> str:
        verdicts = [c.verdict for c in self.comparisons]
        if not verdicts:
            return "untestable"
        if all(v == "better" for v in verdicts):
            return "reproduced"
        if "not better" in verdicts:
            return "not reproduced"
        return "underpowered"

    def describe(self) -> str:
        word = "lowest" if self.lower else "highest"
        parts = "; ".join(c.describe(self.quantity) for c in self.comparisons)
        return f"{self.target} {word} {self.quantity}: {parts}"


def rank_test(
    target: str,
    counts: dict[str, Count],
    *,
    lower: bool,
    quantity: str,
    effects: dict[str, tuple[float, float]] | None = None,
) -> Ranking:
    """Test "`target` has the lowest (or highest) rate of all in `counts`".

    Each competitor is compared with a one-sided Fisher exact test; a tie, or
    a difference the test does not find although the run had the power to find
    the effect in `effects` (the paper's own rates, by competitor), is "not
    better". Where `effects` has no entry, or the paper's own ranking goes the
    other way, the power is computed for a difference of DEFAULT_EFFECT from the
    competitor's observed rate. Reusable for any table of counts (per protocol).
    """
    mine = counts[target]
    comparisons = []
    for name, other in counts.items():
        if name == target:
            continue
        effect = (effects or {}).get(name)
        claimed = effect is not None and (
            effect[0] < effect[1] if lower else effect[0] > effect[1]
        )
        if not claimed:
            base = other.rate if other.n else 0.5
            shifted = base - DEFAULT_EFFECT if lower else base + DEFAULT_EFFECT
            effect = (min(1.0, max(0.0, shifted)), base)
        comparisons.append(
            Comparison(
                competitor=name,
                target=mine,
                other=other,
                p_value=fisher_one_sided(mine, other, lower=lower),
                p_reverse=fisher_one_sided(mine, other, lower=not lower),
                power=power_one_sided(*effect, mine.n, other.n, lower=lower),
                effect=effect,
            )
        )
    return Ranking(target, quantity, lower, tuple(comparisons))
