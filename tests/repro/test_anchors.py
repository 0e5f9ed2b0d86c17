"""The stock-environment anchor: highway-env's own scene with an IDM ego."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from highway_env.vehicle.behavior import IDMVehicle
from statsmodels.stats.proportion import proportion_confint

from repro import cli
from repro.anchors import ANCHORS, PRESET, Rate, anchor, compare, idm_ego_env
from repro.config import Protocol, load_config
from repro.engine.episode import run_episode
from repro.execution.tasks import episode_seed

SHORT = dataclasses.replace(Protocol(), max_duration_s=3.0)


@pytest.mark.parametrize("env_id", sorted(ANCHORS.values()))
def test_the_ego_is_an_idm_vehicle_in_the_controlled_vehicles_state(env_id):
    env = idm_ego_env(env_id, 3, SHORT)
    base = env.unwrapped
    ego = base.vehicle
    assert type(ego) is IDMVehicle
    assert ego in base.road.vehicles
    assert sum(type(v) is not IDMVehicle for v in base.road.vehicles) == 0
    assert base.config["duration"] == SHORT.max_duration_s
    env.close()


@pytest.mark.filterwarnings("ignore:.*out of date:DeprecationWarning")
def test_the_swap_keeps_the_egos_state():
    env = idm_ego_env("roundabout-v0", 5, SHORT)
    stock = gym.make("roundabout-v0", config=env.unwrapped.config)
    stock.reset(seed=5)
    a, b = env.unwrapped.vehicle, stock.unwrapped.vehicle
    assert type(b) is not IDMVehicle
    np.testing.assert_array_equal(a.position, b.position)
    assert (a.speed, a.heading, a.route) == (b.speed, b.heading, b.route)
    assert a.route[-1][1] == "nxs"  # roundabout-v0's ego route is kept
    env.close()
    stock.close()


def test_the_anchor_is_a_pure_function_of_its_seeds():
    first = anchor("roundabout-v0", range(2), SHORT)
    assert first == anchor("roundabout-v0", range(2), SHORT)
    assert (first.env_id, first.episodes) == ("roundabout-v0", 2)
    assert 0 <= first.collisions <= 2
    assert first.collision_rate == first.collisions / 2


def test_a_rate_has_the_wilson_interval_and_overlap_is_symmetric():
    low, high = proportion_confint(30, 200, alpha=0.05, method="wilson")
    rate = Rate("a", 200, 30)
    assert rate.rate == 0.15
    assert rate.interval == pytest.approx((low, high))
    apart, near = Rate("b", 200, 90), Rate("c", 200, 40)
    assert not rate.overlaps(apart) and not apart.overlaps(rate)
    assert rate.overlaps(near) and near.overlaps(rate)


def test_the_comparison_runs_both_arms_on_the_same_seeds():
    config = load_config(protocol=PRESET)
    short = dataclasses.replace(config, protocol=SHORT)
    rates = compare("roundabout", 2, 0, ["reactive"], short)
    assert [r.arm for r in rates] == [
        "roundabout-v0 IDM ego",
        "idm-stock roundabout iv=reactive",
    ]
    seeds = [episode_seed(0, i) for i in range(2)]
    assert rates[0] == Rate(
        rates[0].arm, 2, anchor("roundabout-v0", seeds, SHORT).collisions
    )
    suite = [
        run_episode(short, "roundabout", "idm-stock", "reactive", s) for s in seeds
    ]
    assert rates[1].collisions == sum(row.outcome == "collision" for row in suite)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--episodes", "0"], "--episodes: must be >= 1, got 0"),
        (["--workers", "0"], "--workers: must be >= 1"),
        (["--seed", "-1"], "--seed: must be >= 0"),
        (["--protocol", "nope"], "protocol: unknown 'nope'"),
        (["--iv-policy", "nobody"], "--iv-policy"),
        (["--out", "/no/such/dir/a.json"], "--out: no such directory"),
    ],
)
def test_bad_anchor_arguments_are_one_line_and_exit_2(argv, message, capsys):
    assert cli.main(["anchor", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
