"""Summary metrics computed from the episodes table (never kept beside it by hand)."""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable
from dataclasses import asdict, dataclass

from repro.engine.episode import EpisodeResult, mean

Z_95 = 1.959963984540054  # standard normal quantile for a two-sided 95 % interval


def wilson_interval(
    successes: int, trials: int, z: float = Z_95
) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (Wilson 1927; statsmodels
    `proportion_confint`), at the two-sided level whose normal quantile is z."""
    if trials <= 0:
        return (math.nan, math.nan)
    from statsmodels.stats.proportion import proportion_confint

    alpha = math.erfc(z / math.sqrt(2))  # two-sided level of the quantile z
    low, high = proportion_confint(successes, trials, alpha=alpha, method="wilson")
    low = 0.0 if successes == 0 else max(0.0, float(low))
    high = 1.0 if successes == trials else min(1.0, float(high))
    return (low, high)


def t_interval(values: list[float], confidence: float = 0.95) -> tuple[float, float]:
    """Student-t interval of the mean (scipy); the mean and standard deviation
    from `statistics` (exactly rounded, the same on every CPU). NaN below two."""
    if len(values) < 2:
        return (math.nan, math.nan)
    from scipy import stats

    scale = statistics.stdev(values) / math.sqrt(len(values))
    if scale == 0.0:
        return (statistics.fmean(values),) * 2
    low, high = stats.t.interval(
        confidence, len(values) - 1, loc=statistics.fmean(values), scale=scale
    )
    return (float(low), float(high))


@dataclass(frozen=True)
class CellResult:
    """The results of one cell (scenario, method, IV policy): a `summary.json` record.

    Rates are fractions in [0, 1] over the episodes that ran without error;
    the rates' intervals are 95 % Wilson intervals (low, high), the time to
    goal's a 95 % Student-t interval of its mean.
    """

    scenario: str
    method: str
    iv_policy: str
    episodes: int  # without error
    errors: int
    collisions: int
    successes: int
    failures: int
    collision_rate: float
    collision_rate_ci: tuple[float, float]
    success_rate: float
    success_rate_ci: tuple[float, float]
    mean_headway_m: float
    iv_collisions: int  # of the collisions, those with the IV (`collided_with`)
    traffic_collisions: int  # those with traffic (the rest: the ramp's obstacle)
    iv_collision_rate: float
    traffic_collision_rate: float
    mean_time_to_goal_s: float  # over the successes
    mean_time_to_goal_s_ci: tuple[float, float]
    mean_progress_ratio: float
    unnecessary_yields: int
    unnecessary_yield_rate: float
    unnecessary_yield_rate_ci: tuple[float, float]
    median_min_ttc_s: float
    median_pet_s: float  # over the episodes with a PET

    def to_dict(self) -> dict:
        """A JSON-ready copy (intervals as lists)."""
        return {
            k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()
        }


def summarize(rows: Iterable[EpisodeResult]) -> list[CellResult]:
    """One result per (scenario, method, iv_policy), in first-appearance order."""
    groups: dict[tuple[str, str, str], list[EpisodeResult]] = {}
    for row in rows:
        groups.setdefault((row.scenario, row.method, row.iv_policy), []).append(row)
    results = []
    for (scenario, method, iv_policy), members in groups.items():
        ok = [r for r in members if not r.error]
        n = len(ok)
        collisions = sum(r.outcome == "collision" for r in ok)
        with_iv = sum(r.collided_with == "iv" for r in ok)
        with_traffic = sum(r.collided_with == "traffic" for r in ok)
        successes = sum(r.outcome == "success" for r in ok)
        headways = [r.headway_m for r in ok if not math.isnan(r.headway_m)]
        times = [r.time_to_goal_s for r in ok if r.outcome == "success"]
        unnecessary = sum(r.unnecessary_yield for r in ok)
        results.append(
            CellResult(
                scenario=scenario,
                method=method,
                iv_policy=iv_policy,
                episodes=n,
                errors=len(members) - n,
                collisions=collisions,
                successes=successes,
                failures=n - collisions - successes,
                collision_rate=collisions / n if n else math.nan,
                collision_rate_ci=wilson_interval(collisions, n),
                success_rate=successes / n if n else math.nan,
                success_rate_ci=wilson_interval(successes, n),
                mean_headway_m=mean(headways),
                iv_collisions=with_iv,
                traffic_collisions=with_traffic,
                iv_collision_rate=with_iv / n if n else math.nan,
                traffic_collision_rate=with_traffic / n if n else math.nan,
                mean_time_to_goal_s=mean(times),
                mean_time_to_goal_s_ci=t_interval(times),
                mean_progress_ratio=mean(
                    [r.progress_ratio for r in ok if not math.isnan(r.progress_ratio)]
                ),
                unnecessary_yields=unnecessary,
                unnecessary_yield_rate=unnecessary / n if n else math.nan,
                unnecessary_yield_rate_ci=wilson_interval(unnecessary, n),
                median_min_ttc_s=_median([r.min_ttc_s for r in ok]),
                median_pet_s=_median([r.pet_s for r in ok]),
            )
        )
    return results


def _median(values: list[float]) -> float:
    """The median of the values that are not NaN (NaN if none)."""
    kept = [v for v in values if not math.isnan(v)]
    return statistics.median(kept) if kept else math.nan
