"""Protocols under uncertainty: every knob off is the paper protocol exactly,
every knob on changes episodes, presets load, and runs stay deterministic."""

from __future__ import annotations

import dataclasses
import functools

import pytest

from repro.config import (
    ConfigError,
    RunConfig,
    config_from_dict,
    load_config,
    protocol_presets,
)
from repro.engine.episode import run_episode
from repro.engine.uncertainty import Uncertainty
from repro.execution.runner import run_tasks
from repro.execution.tasks import episode_seed, grid
from repro.scenarios import SCENARIO_CLASSES

ON = {
    "iv_switch_rate_hz": 2.0,
    "iv_onset_delay_s": [0.5, 1.5],
    "position_noise_m": 3.0,
    "speed_noise_mps": 2.0,
    "acceleration_noise_mps2": 2.0,
    "perception_latency_s": 0.5,
    "misread_going_rate": 1.0,
    "misread_yielding_rate": 1.0,
    "ev_actuation_delay_s": 0.8,
    "initial_position_jitter_m": 3.0,
    "initial_speed_jitter_mps": 1.0,
    "traffic_randomize_behavior": True,
}
"""Each knob at a value strong enough to change some episode of `_episodes`."""
METHOD_FOR = {
    "acceleration_noise_mps2": "qg-g4",
    "misread_going_rate": "qg-g4",
    "misread_yielding_rate": "qg-g4",
    "traffic_randomize_behavior": "idm",
}
ESTIMATE = RunConfig().estimate  # the default IV-acceleration estimate


def _episodes(config, method="cor-mp", n=6):
    return [
        repr(
            run_episode(config, scenario, method, "uniform", episode_seed(0, i), i)
        )  # repr: NaN equals NaN
        for scenario in SCENARIO_CLASSES
        for i in range(n)
    ]


def test_every_knob_is_listed_here():
    assert set(ON) == {f.name for f in dataclasses.fields(Uncertainty)}


@pytest.mark.parametrize("knob", sorted(ON))
def test_a_knob_off_is_the_default_and_on_changes_episodes(knob):
    off = dataclasses.fields(Uncertainty)[list(ON).index(knob)].default
    off = list(off) if isinstance(off, tuple) else off
    assert config_from_dict({"uncertainty": {knob: off}}) == RunConfig()
    method, traffic = METHOD_FOR.get(knob, "cor-mp"), "traffic" in knob
    turned_on = config_from_dict({**_extra(traffic), "uncertainty": {knob: ON[knob]}})
    assert _episodes_off(method, traffic) != _episodes(turned_on, method)


def _extra(traffic: bool) -> dict:
    return {"protocol": {"background_vehicles": 2}} if traffic else {}


@functools.cache
def _episodes_off(method: str, traffic: bool) -> list[str]:
    """Every knob off, run once for all the knobs with that method and traffic."""
    return _episodes(config_from_dict(_extra(traffic)), method)


def test_the_paper_preset_is_the_default_config():
    assert load_config(protocol="paper") == load_config() == RunConfig()


def test_every_shipped_preset_loads_and_has_a_description():
    presets = protocol_presets()
    required = {"paper", "uncertain-iv", "noisy-perception", "dense-traffic"}
    assert required | {"uncertain"} <= set(presets)
    for name, description in presets.items():
        assert description, name
        load_config(protocol=name)


@pytest.mark.parametrize(
    ("protocol", "message"),
    [("nonsense", "protocol: unknown 'nonsense'"), ("x.toml", "no such file")],
)
def test_a_bad_protocol_names_what_is_allowed(protocol, message):
    with pytest.raises(ConfigError, match=message):
        load_config(protocol=protocol)


def test_negative_knobs_are_refused():
    with pytest.raises(ConfigError, match="uncertainty.position_noise_m: must be >= 0"):
        config_from_dict({"uncertainty": {"position_noise_m": -1.0}})


@pytest.mark.parametrize("preset", ["uncertain", "dense-traffic"])
def test_runs_under_a_preset_do_not_depend_on_worker_count(tmp_path, preset):
    config = load_config(protocol=preset)
    tasks = grid(list(SCENARIO_CLASSES), ["qg-g4", "mobil"], ["uniform"], 4, 3)
    run_tasks(tasks, config, tmp_path / "w1", workers=1, progress=False)
    run_tasks(tasks, config, tmp_path / "w2", workers=2, progress=False)
    one = (tmp_path / "w1" / "episodes.parquet").read_bytes()
    assert one == (tmp_path / "w2" / "episodes.parquet").read_bytes()


def test_perception_is_exact_exactly_when_every_declared_perception_knob_is_off():
    from dataclasses import fields, replace

    from repro.engine.uncertainty import Uncertainty, perception_knobs

    knobs = perception_knobs()
    assert set(knobs) == {
        "position_noise_m",
        "speed_noise_mps",
        "acceleration_noise_mps2",
        "perception_latency_s",
        "misread_going_rate",
        "misread_yielding_rate",
    }
    for f in fields(Uncertainty):
        value = (0.0, 1.0) if isinstance(f.default, tuple) else type(f.default)(1)
        turned_on = replace(Uncertainty(), **{f.name: value})
        assert turned_on.perceives_exactly == (f.name not in knobs), f.name


def test_a_bool_knob_takes_true_or_false_only():
    import pytest

    from repro.config import ConfigError, config_from_dict

    on = config_from_dict({"uncertainty": {"traffic_randomize_behavior": True}})
    assert on.uncertainty.traffic_randomize_behavior is True
    with pytest.raises(ConfigError, match="traffic_randomize_behavior: expected true"):
        config_from_dict({"uncertainty": {"traffic_randomize_behavior": 1}})


def _traffic_scene(background: int):
    """An intersection scene with `background` vehicles behind the IV."""
    import numpy as np

    from repro.scenarios import get_scenario

    world = get_scenario("intersection", RunConfig())
    initial = world.sample_initial(np.random.default_rng(2), 1.0)
    return world.build(initial, np.random.RandomState(0), background)


def _kinematics(vehicle):
    return (*vehicle.position.tolist(), float(vehicle.speed), vehicle.lane_index)


def test_traffic_is_perceived_through_the_iv_s_channel_and_the_truth_kept():
    import numpy as np

    from repro.engine.uncertainty import Perception, perceived

    noisy = Uncertainty(position_noise_m=1.0, speed_noise_mps=0.5)
    scene = _traffic_scene(2)
    truth = [_kinematics(v) for v in scene.road.vehicles]
    seen = Perception(noisy, np.random.default_rng(0), 1 / 15, ESTIMATE).observe(scene)
    assert [_kinematics(v) for v in scene.road.vehicles] == truth
    assert len(perceived(seen)) == 3 and _kinematics(seen.ev) == truth[0]  # exact
    for real, blurred in zip(perceived(scene), perceived(seen), strict=True):
        assert blurred.position.tolist() != real.position.tolist()
        assert blurred.speed != real.speed
    # the IV's draws come first: its perceived state does not depend on traffic
    alone = Perception(noisy, np.random.default_rng(0), 1 / 15, ESTIMATE)
    iv_alone = alone.observe(_traffic_scene(0)).iv
    assert _kinematics(iv_alone) == _kinematics(seen.iv)


def test_every_perceived_vehicle_is_seen_as_late_as_the_iv():
    import numpy as np

    from repro.engine.uncertainty import Perception, perceived

    dt = 1 / 15
    late = Uncertainty(perception_latency_s=3 * dt)
    scene = _traffic_scene(2)
    perception = Perception(late, np.random.default_rng(0), dt, ESTIMATE)
    states = []
    for _ in range(6):
        perception.record(scene)
        states.append([_kinematics(v) for v in perceived(scene)])
        scene.road.act()
        scene.road.step(dt)
    seen = perception.observe(scene)
    assert [_kinematics(v) for v in perceived(seen)] == states[-4]
    assert [_kinematics(v) for v in perceived(scene)] != states[-4]
