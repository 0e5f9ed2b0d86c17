"""The learned policies beside QG-G4 and the baselines, per robustness arm.

A learned method (`Traits.learned`: `learned`, or a `policy:PATH` in a run)
stays out of the paper's ranking tests, which keep to the methods the paper's
claims are about. Here it is compared, in each scenario and preset, with
QG-G4 and every baseline on CR (lower is better) and SR (higher is better):
one-sided Fisher exact tests each way with the Newcombe interval of the
difference (`claims.ranktest.rank_test`'s comparisons), unadjusted, in the
same arm (`cells.Arm`), and a preset other than the one it was trained on is
marked out of distribution.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import baseline_policies
from repro.methods import get_method, is_learned
from repro.reproduce.cells import Arm
from repro.reproduce.claims.ranktest import Comparison, rank_test
from repro.reproduce.claims.stats import ALPHA, Count
from repro.reproduce.table import pct

NOTE = (
    "Learned policies (kept out of the ranking tests above) against QG-G4 and "
    "the baselines: each difference is the learned policy's rate minus the "
    "other's with its 95 % Newcombe interval; 'lower' or 'higher' where a "
    "one-sided Fisher exact test finds it at 5 % (unadjusted), '~' otherwise."
)


@dataclass(frozen=True)
class LearnedComparison:
    """One learned method in one scenario in one arm."""

    arm: Arm
    scenario: str
    method: str
    trained_on: str  # the preset it was trained on
    collision: tuple[Comparison, ...]
    success: tuple[Comparison, ...]

    @property
    def preset(self) -> str:
        return self.arm.preset

    @property
    def distribution(self) -> str:
        if self.preset == self.trained_on:
            return "in distribution"
        return f"out of distribution (trained on {self.trained_on})"

    def describe(self) -> str:
        def one(quantity: str, comparisons, lower: bool) -> str:
            own = pct(comparisons[0].target.rate) if comparisons else "-"
            parts = [_versus(c, lower) for c in comparisons]
            return f"{quantity} {own}: " + "; ".join(parts)

        return (
            f"{self.method} in {self.scenario}, {self.distribution}: "
            f"{one('CR', self.collision, True)}. {one('SR', self.success, False)}"
        )


def _versus(c: Comparison, lower: bool) -> str:
    """`c` as text: the other's rate, the difference, what the tests find."""
    better, worse = ("lower", "higher") if lower else ("higher", "lower")
    word = better if c.p_value < ALPHA else worse if c.p_reverse < ALPHA else "~"
    d = c.difference
    if d.difference is None:
        return f"vs {c.competitor} {pct(c.other.rate)} ({word})"
    return (
        f"vs {c.competitor} {pct(c.other.rate)} ({100 * d.difference:+.1f} "
        f"[{100 * d.low:+.1f}, {100 * d.high:+.1f}] points, {word})"
    )


def comparisons(rows: list, target: str) -> list[LearnedComparison]:
    """Every learned method of `rows` (`robustness.RobustnessRow`s) against
    `target` (QG-G4) and the baselines."""
    learned = [m for m in dict.fromkeys(r.row.method for r in rows) if is_learned(m)]
    others = [target, *baseline_policies()]
    found = []
    for method in learned:
        trained_on = get_method(method).params().get("trained_on", {})
        for arm, scenario in dict.fromkeys((r.arm, r.row.scenario) for r in rows):
            cell = {
                r.row.method: r.row
                for r in rows
                if (r.arm, r.row.scenario) == (arm, scenario)
            }
            if method not in cell:
                continue
            names = [method, *(m for m in others if m in cell)]
            tests = []
            for lower, count in ((True, "collisions"), (False, "successes")):
                counts = {
                    m: Count(getattr(cell[m], count), cell[m].episodes) for m in names
                }
                ranking = rank_test(
                    method, counts, lower=lower, quantity="CR" if lower else "SR"
                )
                tests.append(ranking.comparisons)
            found.append(
                LearnedComparison(
                    arm,
                    scenario,
                    method,
                    str(trained_on.get("protocol", "unknown")),
                    *tests,
                )
            )
    return found
