"""Aggregates across tasks in the manner of rliable (Agarwal et al. 2021).

`task_outcomes` and `write_aggregates` take the robustness section's `Results`
(its points are the tasks) and write `aggregates.csv` and its figure.

A task is one scenario x preset x loop cell of the robustness section; each
method has its episodes there (`TaskOutcomes`). Two pure functions summarise
them across tasks:

- `probability_of_improvement`: for every ordered pair of methods (X, Y), the
  average over tasks of P(X's episode is better than Y's) + P(tie) / 2 (the
  Mann-Whitney U over n_X n_Y), for collisions (no collision beats one) and for
  time to goal (a success beats a failure, a shorter time a longer one), with a
  95 % stratified-bootstrap percentile interval: episodes are resampled with
  replacement within each task and method (each its own stratum) by numpy's
  Generator with a fixed seed; for binary outcomes a resample's mean is drawn
  directly (binomial with the sample's rate: the same distribution as
  resampling the episodes, and a thousand times cheaper);
- `performance_profiles`: per method, the fraction of tasks whose CR (or mean
  time to goal) is at most each threshold.

`figure` draws both. The rliable package itself is not used: it needs equal
episode counts per task (a runs x tasks matrix) and finite scores, so failures
without a time to goal do not fit, its dependency pins (arch < 8, seaborn,
pandas) exceed this project's. scipy.stats.bootstrap would resample each
task-method sample on its own too, but draws every episode index, which makes
the coverage test (tests/reproduce/test_coverage.py) minutes long.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats as scipy_stats

from repro.experiments.results import Results
from repro.reproduce.cells import PRESETS, robustness_point
from repro.rundir import files

TARGET = "qg-g4"  # the method compared with every other across tasks

METRICS = ("collision", "time_to_goal")
CONFIDENCE = 0.95
RESAMPLES = 2000
SEED = 20211
"""Fixed seed of every bootstrap (results are a pure function of the inputs)."""


@dataclass(frozen=True)
class TaskOutcomes:
    """One method's episodes in one task (scenario x preset x loop cell).

    `collided[i]`: episode i ended in a collision; `time_to_goal_s[i]`: its
    time to goal in seconds, NaN where it did not succeed.
    """

    scenario: str
    preset: str
    loop: str
    method: str
    collided: tuple[bool, ...]
    time_to_goal_s: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.collided:
            raise ValueError(f"{self.task} {self.method}: no episodes")
        if len(self.collided) != len(self.time_to_goal_s):
            raise ValueError(f"{self.task} {self.method}: one time per episode")

    @property
    def task(self) -> tuple[str, str, str]:
        return (self.scenario, self.preset, self.loop)

    def scores(self, metric: str) -> np.ndarray:
        """Higher is better: 1 - collided, or minus the time (failures -inf)."""
        if metric == "collision":
            return 1.0 - np.asarray(self.collided, dtype=float)
        if metric == "time_to_goal":
            t = np.asarray(self.time_to_goal_s, dtype=float)
            return np.where(np.isnan(t), -np.inf, -t)
        raise ValueError(f"unknown metric {metric!r} (one of {METRICS})")


@dataclass(frozen=True)
class Improvement:
    """P(X better than Y) averaged over tasks, with its bootstrap interval."""

    metric: str
    better: str  # X
    than: str  # Y
    tasks: int
    probability: float
    low: float
    high: float
    method: str = "stratified bootstrap, percentile"


@dataclass(frozen=True)
class Profile:
    """Per method, the fraction of tasks at or below each threshold."""

    metric: str  # "collision_rate" or "time_to_goal_s"
    thresholds: tuple[float, ...]
    fractions: dict[str, tuple[float, ...]]


def _by_task(outcomes: list[TaskOutcomes]) -> dict[tuple, dict[str, TaskOutcomes]]:
    found: dict[tuple, dict[str, TaskOutcomes]] = {}
    for o in outcomes:
        if o.method in found.setdefault(o.task, {}):
            raise ValueError(f"{o.task}: method {o.method} given twice")
        found[o.task][o.method] = o
    return found


def _mann_whitney(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + P(X = Y) / 2 along the last axis (average ranks, scipy)."""
    n, m = x.shape[-1], y.shape[-1]
    if np.isin(x, (0.0, 1.0)).all() and np.isin(y, (0.0, 1.0)).all():
        # binary scores: U / (n m) is 1/2 + (mean x - mean y) / 2 exactly
        return 0.5 + (x.mean(axis=-1) - y.mean(axis=-1)) / 2
    ranks = scipy_stats.rankdata(np.concatenate([x, y], axis=-1), axis=-1)
    u = ranks[..., :n].sum(axis=-1) - n * (n + 1) / 2
    return u / (n * m)


def _binary(x: np.ndarray) -> bool:
    return bool(((x == 0.0) | (x == 1.0)).all())


def _resampled(x: np.ndarray, y: np.ndarray, rng, resamples: int) -> np.ndarray:
    """P(X better than Y) on `resamples` stratified resamples of one task."""
    if _binary(x) and _binary(y):
        mx = rng.binomial(x.size, x.mean(), resamples) / x.size
        my = rng.binomial(y.size, y.mean(), resamples) / y.size
        return 0.5 + (mx - my) / 2
    ix = rng.integers(0, x.size, (resamples, x.size))
    iy = rng.integers(0, y.size, (resamples, y.size))
    return _mann_whitney(x[ix], y[iy])


def probability_of_improvement(
    outcomes: list[TaskOutcomes],
    metric: str = "collision",
    *,
    resamples: int = RESAMPLES,
    seed: int = SEED,
    confidence: float = CONFIDENCE,
    target: str | None = None,
) -> list[Improvement]:
    """Every ordered pair of methods present in every task, over the tasks
    (with `target`: only the pairs (target, Y) and (Y, target))."""
    tasks = _by_task(outcomes)
    methods = [
        m
        for m in dict.fromkeys(o.method for o in outcomes)
        if all(m in by for by in tasks.values())
    ]
    found = []
    for x in methods:
        for y in methods:
            if x == y or (target is not None and target not in (x, y)):
                continue
            pairs = [(by[x].scores(metric), by[y].scores(metric))
                     for by in tasks.values()]  # fmt: skip
            point = float(np.mean([_mann_whitney(a, b) for a, b in pairs]))
            rng = np.random.default_rng(seed)
            boot = np.mean([_resampled(a, b, rng, resamples) for a, b in pairs], axis=0)
            tail = (1 - confidence) / 2
            low, high = (float(v) for v in np.quantile(boot, [tail, 1 - tail]))
            found.append(Improvement(metric, x, y, len(tasks), point, low, high))
    return found


def performance_profiles(
    outcomes: list[TaskOutcomes], thresholds=None, metric: str = "collision_rate"
) -> Profile:
    """Fraction of tasks with the method's CR (or mean time to goal over its
    successes; a task without one counts as never reached) at most each
    threshold (Agarwal et al. 2021, Fig. 3, on task means)."""
    tasks = _by_task(outcomes)
    values: dict[str, list[float]] = {}
    for by in tasks.values():
        for method, o in by.items():
            if metric == "collision_rate":
                v = float(np.mean(o.collided))
            elif metric == "time_to_goal_s":
                t = np.asarray(o.time_to_goal_s, dtype=float)
                v = float(np.nanmean(t)) if np.any(~np.isnan(t)) else math.inf
            else:
                raise ValueError(f"unknown metric {metric!r}")
            values.setdefault(method, []).append(v)
    if thresholds is None:
        finite = [v for vs in values.values() for v in vs if math.isfinite(v)]
        top = max(finite, default=1.0)
        thresholds = np.linspace(0.0, top, 101)
    thresholds = tuple(float(t) for t in thresholds)
    fractions = {
        m: tuple(float(np.mean(np.asarray(vs) <= t)) for t in thresholds)
        for m, vs in values.items()
    }
    return Profile(metric, thresholds, fractions)


def figure(improvements: list[Improvement], profiles: list[Profile]):
    """Probability of improvement with intervals (one row per pair) beside each
    performance profile; returns the matplotlib figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        1, 1 + len(profiles), figsize=(6 + 4.5 * len(profiles), 0.5 + 0.3 * max(
            len(improvements), 8))
    )  # fmt: skip
    axes = np.atleast_1d(axes)
    ax = axes[0]
    labels = [f"{i.better} > {i.than} ({i.metric})" for i in improvements]
    y = np.arange(len(improvements))
    p = np.array([i.probability for i in improvements])
    err = np.array(
        [[i.probability - i.low, i.high - i.probability] for i in improvements]
    )
    ax.errorbar(p, y, xerr=err.T if len(err) else None, fmt="o", capsize=3)
    ax.axvline(0.5, color="grey", linestyle="--")
    ax.set_yticks(y, labels, fontsize=7)
    ax.set_xlim(0, 1)
    ax.set_xlabel("P(X better than Y), 95 % stratified bootstrap")
    for ax, profile in zip(axes[1:], profiles, strict=True):
        for method, fractions in profile.fractions.items():
            ax.step(profile.thresholds, fractions, where="post", label=method)
        ax.set_xlabel(f"threshold τ on {profile.metric}")
        ax.set_ylabel("fraction of tasks at or below τ")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def task_outcomes(results: Results) -> list[TaskOutcomes]:
    """Each compared method's episodes per task (scenario x preset x the
    preset's decision loop), for the aggregates across tasks: a success's
    `time_to_goal_s`, NaN for the others."""
    found = []
    for preset in PRESETS:
        point = robustness_point(preset)
        loop = results.experiment.point(point).config.protocol.decision
        for cell in results.compared(point):
            rows = results.rows(point, cell.key)
            if rows:
                found.append(
                    TaskOutcomes(
                        cell.scenario,
                        preset,
                        loop,
                        cell.method,
                        tuple(r.outcome == "collision" for r in rows),
                        tuple(
                            r.time_to_goal_s if r.outcome == "success" else math.nan
                            for r in rows
                        ),
                    )
                )
    return found


AGGREGATE_FIELDS = ("metric", "better", "than", "tasks", "probability", "low", "high")


def write_aggregates(results: Results, out: Path) -> tuple[list, list[Path]]:
    """QG-G4 against every method across the tasks (probability of improvement
    with stratified-bootstrap intervals, performance profiles of CR and time to
    goal; `aggregates`): `aggregates.csv` and `figures/fig_aggregates.png`."""
    from repro.reproduce import figures

    outcomes = task_outcomes(results)
    improvements = [
        i
        for metric in METRICS
        for i in probability_of_improvement(outcomes, metric, target=TARGET)
    ]
    profiles = [
        performance_profiles(outcomes, metric=metric)
        for metric in ("collision_rate", "time_to_goal_s")
    ]
    stream = io.StringIO()
    writer = csv.writer(stream)
    writer.writerow(AGGREGATE_FIELDS)
    for i in improvements:
        writer.writerow([getattr(i, name) for name in AGGREGATE_FIELDS])
    files.write_text(out / "aggregates.csv", stream.getvalue())
    fig = figure(improvements, profiles)
    return improvements, [figures._save(fig, out / "figures" / "fig_aggregates.png")]
