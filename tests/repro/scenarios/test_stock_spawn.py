"""The `highway-env-traffic` preset: the EV, the IV and the traffic placed as
highway-env's roundabout-v0 and merge-v0 place their vehicles."""

from __future__ import annotations

import dataclasses
import math
import warnings

import gymnasium as gym
import highway_env  # noqa: F401  (registers roundabout-v0 and merge-v0)
import numpy as np
import pytest
from highway_env.vehicle.behavior import IDMVehicle

from repro import cli
from repro.config import ConfigError, config_from_dict, load_config
from repro.engine.episode import run_episode
from repro.scenarios import get_scenario
from repro.scenarios.roundabout import STOCK

PRESET = "highway-env-traffic"
CONFIG = load_config(protocol=PRESET)


def _scene(name: str, seed: int):
    world = get_scenario(name, CONFIG)
    initial = world.sample_initial(np.random.default_rng(seed), 1.0)
    return world.build(initial, np.random.RandomState(seed))


def _stock(env_id: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(env_id)
    env.reset(seed=0)
    return env.unwrapped


def test_the_preset_sets_the_stock_spawn_in_both_paper_scenarios_only():
    assert CONFIG.scenario("roundabout").spawn == "highway-env"
    assert CONFIG.scenario("merging").spawn == "highway-env"
    assert CONFIG.scenario("intersection") == load_config().scenario("intersection")
    assert CONFIG.protocol == load_config().protocol
    assert load_config().scenario("roundabout").spawn == "conflict"


def test_the_roundabout_ev_starts_where_roundabout_v0_puts_its_ego():
    stock = _stock("roundabout-v0")
    scene = _scene("roundabout", 0)
    np.testing.assert_allclose(scene.ev.position, stock.vehicle.position, atol=1e-9)
    assert scene.ev.speed == stock.vehicle.speed == STOCK.ev_speed_mps
    assert scene.ev.route[-1][1] == stock.vehicle.route[-1][1] == "nxs"
    assert math.isnan(scene.initial.conflict_offset_m)


def test_the_roundabout_holds_roundabout_v0s_five_vehicles_on_its_lanes():
    stock = _stock("roundabout-v0")
    scene = _scene("roundabout", 3)
    lanes = [v.lane_index[:2] for v in scene.road.vehicles]
    assert len(lanes) == len(stock.road.vehicles) == 5
    assert lanes[1] in {("wx", "we"), ("we", "sx")} and scene.iv.lane_index[2] == 1
    assert lanes[4] == ("eer", "ees")
    others = scene.road.vehicles[2:]
    assert all(type(v) is IDMVehicle and v.enable_lane_change for v in others)


def test_the_conflict_is_not_forced_the_iv_may_leave_before_the_entry():
    """roundabout-v0's incoming vehicle takes one of three exits: the south
    one (sxr) is before the EV's entry."""
    exits = {_scene("roundabout", seed).iv.route[-1][1] for seed in range(30)}
    assert exits == {"exr", "sxr", "nxr"}
    iv_speeds = [_scene("roundabout", seed).iv.speed for seed in range(30)]
    assert np.std(iv_speeds) > 0.5  # drawn, not fixed


def test_merging_places_merge_v0s_ramp_vehicle_as_the_ev_and_its_ego_as_the_iv():
    stock = _stock("merge-v0")
    merging_vehicle = stock.road.vehicles[-1]
    scene = _scene("merging", 0)
    np.testing.assert_allclose(scene.ev.position, merging_vehicle.position, atol=1e-9)
    np.testing.assert_allclose(scene.iv.position, stock.vehicle.position, atol=1e-9)
    assert (scene.ev.speed, scene.iv.speed) == (20.0, stock.vehicle.speed)
    assert len(scene.road.vehicles) == len(stock.road.vehicles) == 5
    xs = [v.position[0] for v in scene.road.vehicles[2:]]
    for x, expected in zip(xs, (90.0, 70.0, 5.0), strict=True):
        assert abs(x - expected) <= 5.0


@pytest.mark.parametrize("scenario", ["roundabout", "merging"])
def test_an_episode_is_a_pure_function_of_its_seed(scenario):
    rows = [run_episode(CONFIG, scenario, "idm-stock", "reactive", 7) for _ in "ab"]
    first, second = (dataclasses.astuple(row) for row in rows)
    assert [str(value) for value in first] == [str(value) for value in second]
    assert rows[0].error == ""  # str(): NaN (p00, conflict_offset_m) equals NaN


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"roundabout": {"spawn": "stock"}}, "roundabout.spawn: 'stock' not allowed"),
        ({"merging": {"spawn": 1}}, "merging.spawn"),
        (
            {"roundabout": {"spawn": "highway-env"},
             "protocol": {"background_vehicles": 2}},
            "protocol.background_vehicles: must be 0 when roundabout.spawn is",
        ),
    ],
)  # fmt: skip
def test_a_bad_spawn_is_one_line_naming_it(raw, message):
    with pytest.raises(ConfigError, match=message) as error:
        config_from_dict(raw)
    assert "\n" not in str(error.value)


def test_a_bad_preset_file_exits_2_at_the_command_line(tmp_path, capsys):
    preset = tmp_path / "bad.toml"
    preset.write_text('[roundabout]\nspawn = "everywhere"\n')
    argv = [
        "run",
        "--method",
        "idm-stock",
        "--episodes",
        "1",
        "--protocol",
        str(preset),
    ]
    assert cli.main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: roundabout.spawn") and err.count("\n") == 1
    assert not (tmp_path / "out").exists()
