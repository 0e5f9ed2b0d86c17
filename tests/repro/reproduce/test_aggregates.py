"""Aggregates across tasks (Agarwal et al. 2021) on synthetic episodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro.reproduce import aggregates
from repro.reproduce.aggregates import TaskOutcomes


def synthetic(rates: dict[str, float], tasks: int = 4, n: int = 200, seed: int = 3):
    rng = np.random.default_rng(seed)
    found = []
    for t in range(tasks):
        for method, rate in rates.items():
            collided = rng.random(n) < rate
            success = ~collided & (rng.random(n) < 0.9)
            times = np.where(success, 10 + 5 * rate + rng.random(n), np.nan)
            found.append(
                TaskOutcomes(
                    "merging", f"preset{t % 2}", f"loop{t // 2}", method,
                    tuple(bool(c) for c in collided), tuple(float(x) for x in times),
                )
            )  # fmt: skip
    return found


def test_probability_of_improvement_on_binary_outcomes():
    data = synthetic({"safe": 0.05, "risky": 0.4})
    found = {(i.better, i.than): i for i in aggregates.probability_of_improvement(data)}
    safe = found[("safe", "risky")]
    # for binary outcomes P(X > Y) + P(tie)/2 = 1/2 + (rate_Y - rate_X)/2
    rate = {
        m: np.mean([o.collided for o in data if o.method == m])
        for m in ("safe", "risky")
    }
    assert safe.probability == pytest.approx(0.5 + (rate["risky"] - rate["safe"]) / 2)
    assert safe.low < safe.probability < safe.high and safe.low > 0.5
    assert found[("risky", "safe")].probability == pytest.approx(1 - safe.probability)
    assert safe.tasks == 4


def test_equal_methods_straddle_one_half_and_the_seed_fixes_the_interval():
    data = synthetic({"a": 0.2, "b": 0.2})
    first = aggregates.probability_of_improvement(data)
    again = aggregates.probability_of_improvement(data)
    assert first == again
    assert first[0].low < 0.5 < first[0].high


def test_time_to_goal_counts_a_failure_as_worst():
    fast = TaskOutcomes("s", "p", "l", "fast", (False, True), (5.0, math.nan))
    slow = TaskOutcomes("s", "p", "l", "slow", (False, False), (9.0, 8.0))
    found = aggregates.probability_of_improvement([fast, slow], "time_to_goal")
    first = next(i for i in found if i.better == "fast")
    # pairs: 5 beats 9 and 8; the failure loses to both: 2 of 4
    assert first.probability == pytest.approx(0.5)


def test_performance_profiles():
    data = synthetic({"safe": 0.05, "risky": 0.4})
    profile = aggregates.performance_profiles(data, [0.0, 0.2, 1.0])
    assert profile.fractions["safe"] == (0.0, 1.0, 1.0)
    assert profile.fractions["risky"] == (0.0, 0.0, 1.0)
    times = aggregates.performance_profiles(data, metric="time_to_goal_s")
    assert times.fractions["safe"][-1] == 1.0
    never = TaskOutcomes("s", "p", "l", "stuck", (False,), (math.nan,))
    stuck = aggregates.performance_profiles([never], [100.0], "time_to_goal_s")
    assert stuck.fractions["stuck"] == (0.0,)


def test_inputs_are_checked():
    with pytest.raises(ValueError, match="one time per episode"):
        TaskOutcomes("s", "p", "l", "m", (True,), ())
    one = TaskOutcomes("s", "p", "l", "m", (True,), (math.nan,))
    with pytest.raises(ValueError, match="twice"):
        aggregates.probability_of_improvement([one, one])


def test_figure(tmp_path):
    pytest.importorskip("matplotlib")
    data = synthetic({"safe": 0.05, "risky": 0.4}, tasks=2, n=50)
    fig = aggregates.figure(
        aggregates.probability_of_improvement(data, resamples=200),
        [
            aggregates.performance_profiles(data),
            aggregates.performance_profiles(data, metric="time_to_goal_s"),
        ],
    )
    fig.savefig(tmp_path / "aggregates.png")
    assert (tmp_path / "aggregates.png").stat().st_size > 1000
    assert len(fig.axes) == 3


def test_a_pair_is_compared_over_the_tasks_both_ran_in():
    data = synthetic({"safe": 0.05, "risky": 0.4}, tasks=4)
    data += synthetic({"narrow": 0.05}, tasks=2)  # runs in the first two only
    found = {(i.better, i.than): i for i in aggregates.probability_of_improvement(data)}
    assert found[("safe", "risky")].tasks == 4
    assert found[("narrow", "risky")].tasks == found[("safe", "narrow")].tasks == 2
