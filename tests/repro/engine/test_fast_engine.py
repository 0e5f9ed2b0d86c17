"""The fast engine (`protocol.engine = "fast"`) is highway-env's, answer for answer.

Its lanes and vehicle models are checked against highway-env's on random
states, and whole episodes against the `highway-env` engine under every
shipped preset: every discrete column equal, every float within `FLOAT_REL_TOL`
(they are bit-for-bit equal on CPUs whose numpy uses libm's sin and cos; on
AVX-512 ones numpy's own differ in the last bit, `tests/regression/fixed_point.py`).
The whole fixed point on the fast engine is `tests/regression/test_fixed_point.py`'s
slow test.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from highway_env.vehicle.objects import Landmark

from repro.cli import main
from repro.config import (
    ENGINES,
    SCENARIOS,
    ConfigError,
    RunConfig,
    load_config,
    protocol_presets,
    with_overrides,
)
from repro.engine.episode import FIELDS, Trace, run_episode
from repro.engine.fast import adopt
from repro.engine.fast.lanes import FAST_LANES, fast_network
from repro.engine.iv_policies import IV_POLICIES
from repro.execution.tasks import episode_seed
from repro.methods import methods
from repro.scenarios import SCENARIO_CLASSES, get_scenario

FLOAT_REL_TOL = 1e-9


def _numpy_is_libm() -> bool:
    """Whether numpy's float64 transcendental functions here are libm's (`math`'s)."""
    x = np.random.default_rng(0).uniform(-4.0, 4.0, 2000)
    pairs = [
        (np.sin, math.sin), (np.cos, math.cos), (np.tan, math.tan),
        (np.arctan, math.atan), (np.arcsin, math.asin),
    ]  # fmt: skip
    inside = np.clip(x, -1.0, 1.0)
    return all(
        np.array_equal(f(inside), [g(v) for v in inside.tolist()]) for f, g in pairs
    ) and np.array_equal(
        np.arctan2(x, x[::-1]),
        [math.atan2(a, b) for a, b in zip(x, x[::-1], strict=True)],
    )


EXACT = _numpy_is_libm()
"""Model answers are compared bit for bit where numpy's functions are libm's (this
project's machines); elsewhere (AVX-512) within `MODEL_TOL`."""
MODEL_TOL = 1e-12


def _equal(a, b) -> bool:
    if EXACT or not isinstance(a, float):
        return a == b
    return math.isclose(a, b, rel_tol=MODEL_TOL, abs_tol=MODEL_TOL)


def _equal_all(a, b) -> bool:
    return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))


def _lane_pairs(scenario: str):
    network = SCENARIO_CLASSES[scenario].make_network()
    fast = fast_network(network)
    for a, roads in network.graph.items():
        for b, lanes in roads.items():
            for i, lane in enumerate(lanes):
                yield lane, fast.graph[a][b][i]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_lane_query_equals_highway_envs(scenario):
    rng = np.random.default_rng(1)
    checked = 0
    for lane, fast in _lane_pairs(scenario):
        assert type(fast) is FAST_LANES[type(lane)]
        for _ in range(40):
            s = rng.uniform(-10.0, lane.length + 10.0)
            position = lane.position(s, rng.uniform(-6.0, 6.0))
            heading = float(rng.uniform(-4.0, 4.0))
            margin = float(rng.choice([0.0, 1.0]))
            long, lat = lane.local_coordinates(position)
            assert _equal_all(fast.local_coordinates(position), (long, lat))
            assert _equal(fast.heading_at(s), float(lane.heading_at(s)))
            assert fast.width_at(s) == lane.width_at(s)
            assert fast.on_lane(position, margin=margin) == lane.on_lane(
                position, margin=margin
            )
            assert fast.on_lane(position, long, lat, 1) == lane.on_lane(
                position, long, lat, 1
            )
            assert fast.is_reachable_from(position) == lane.is_reachable_from(position)
            assert fast.after_end(position) == lane.after_end(position)
            assert _equal(fast.distance(position), float(lane.distance(position)))
            assert _equal(
                fast.distance_with_heading(position, heading),
                float(lane.distance_with_heading(position, heading)),
            )
            assert _equal(
                fast.local_angle(heading, s), float(lane.local_angle(heading, s))
            )
            checked += 1
    assert checked > 100


def _twin_scenes(scenario: str, seed: int):
    """The same freshly built scene twice: on highway-env and on the fast engine."""
    world = get_scenario(scenario, load_config())
    initial = world.sample_initial(np.random.default_rng(seed), 1.0)
    scene = world.build(initial, np.random.RandomState(seed), 2)
    memo = {id(world): world, id(scene.road.network): scene.road.network}
    return scene, adopt(copy.deepcopy(scene, memo))


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_vehicle_model_equals_highway_envs(scenario):
    """Steering and speed control, IDM, the neighbour search, each vehicle's act
    (the traffic's MOBIL among it) and one integration step with its lane
    search, from the same random states of every vehicle of a scene with traffic."""
    rng = np.random.default_rng(2)
    scene, fast = _twin_scenes(scenario, 3)
    network = scene.road.network
    lanes = [
        (a, b, i)
        for a, roads in network.graph.items()
        for b, all_lanes in roads.items()
        for i in range(len(all_lanes))
    ]
    for _ in range(30):
        for one, other in zip(scene.road.vehicles, fast.road.vehicles, strict=True):
            lane_index = lanes[rng.integers(len(lanes))]
            lane = network.get_lane(lane_index)
            s = rng.uniform(0.0, lane.length)
            state = dict(
                position=lane.position(s, rng.uniform(-3.0, 3.0)),
                heading=float(lane.heading_at(s) + rng.normal(0.0, 0.3)),
                speed=float(rng.uniform(-1.0, 25.0)),
                target_speed=float(rng.uniform(0.0, 25.0)),
                lane_index=lane_index,
                target_lane_index=lanes[rng.integers(len(lanes))],
                timer=float(rng.uniform(0.0, 2.0)),
                enable_lane_change=bool(rng.integers(2)),
                action={
                    "steering": float(rng.uniform(-1.2, 1.2)),
                    "acceleration": float(rng.uniform(-6.0, 6.0)),
                },
            )
            for vehicle, net in ((one, network), (other, fast.road.network)):
                for key, value in state.items():
                    setattr(vehicle, key, copy.deepcopy(value))
                vehicle.lane = net.get_lane(lane_index)
        stop = Landmark(scene.road, scene.road.vehicles[1].position + [8.0, 0.0])
        for one, other in zip(scene.road.vehicles, fast.road.vehicles, strict=True):
            target = one.target_lane_index
            assert _equal(other.steering_control(target), one.steering_control(target))
            assert other.speed_control(12.0) == one.speed_control(12.0)
            front, _ = scene.road.neighbour_vehicles(one)
            fast_front, _ = fast.road.neighbour_vehicles(other)
            assert _index(fast, fast_front) == _index(scene, front)
            assert _equal(
                float(other.acceleration(other, fast_front)),
                float(one.acceleration(one, front)),
            )
            assert _equal(
                float(other.acceleration(other, stop)),
                float(one.acceleration(one, stop)),
            )
            assert _equal(
                float(other.desired_gap(other, stop)), float(one.desired_gap(one, stop))
            )
        for one, other in zip(scene.road.vehicles, fast.road.vehicles, strict=True):
            one.act()
            other.act()
            assert other.target_lane_index == one.target_lane_index
            assert _equal_all(
                [float(other.action[k]) for k in ("steering", "acceleration")],
                [float(one.action[k]) for k in ("steering", "acceleration")],
            )
        for one, other in zip(scene.road.vehicles, fast.road.vehicles, strict=True):
            one.step(1 / 15)
            other.step(1 / 15)
            assert _equal_all(other.position.tolist(), one.position.tolist())
            assert _equal_all(
                (float(other.heading), other.speed), (float(one.heading), one.speed)
            )
            assert other.lane_index == one.lane_index


def _index(scene, vehicle) -> int | None:
    everything = scene.road.vehicles + scene.road.objects
    return None if vehicle is None else everything.index(vehicle)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return math.isclose(a, b, rel_tol=FLOAT_REL_TOL, abs_tol=0.0)
    return a == b


def _differences(reference, fast) -> list[str]:
    return [
        f"{name}: {getattr(reference, name)!r} != {getattr(fast, name)!r}"
        for name in FIELDS
        if not _same(getattr(reference, name), getattr(fast, name))
    ]


@pytest.mark.parametrize("preset", sorted(protocol_presets()))
def test_both_engines_give_the_same_rows_under_every_preset(preset):
    """Every method in every scenario, the IV policies in turn, one episode each."""
    reference = load_config(protocol=preset)
    fast = with_overrides(reference, {"protocol.engine": "fast"})
    found = []
    for s, scenario in enumerate(SCENARIOS):
        for m, method in enumerate(methods()):
            iv_policy = list(IV_POLICIES)[(s + m) % len(IV_POLICIES)]
            seed = episode_seed(11, 7 * s + m)
            rows = [
                run_episode(config, scenario, method, iv_policy, seed)
                for config in (reference, fast)
            ]
            found += [
                f"{scenario} {method} {iv_policy}: {text}"
                for text in _differences(*rows)
            ]
    assert found == [], "\n".join(found[:20])


@pytest.mark.parametrize("preset", ["paper", "uncertain"])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_both_engines_fill_the_same_trace(preset, scenario):
    """The trace a recording and the per-episode metrics read: the same arrays,
    decisions and events on both engines."""
    reference = load_config(protocol=preset)
    traces = []
    for engine in ("highway-env", "fast"):
        trace = Trace()
        config = with_overrides(reference, {"protocol.engine": engine})
        run_episode(config, scenario, "idm", "uniform", episode_seed(5, 1), trace=trace)
        traces.append(trace)
    one, other = traces
    for name, column in one.arrays().items():
        assert other.arrays()[name].shape == column.shape
        np.testing.assert_allclose(other.arrays()[name], column, rtol=FLOAT_REL_TOL)
    assert other.events == one.events
    assert [t for t, _ in other.decisions] == [t for t, _ in one.decisions]
    assert [d.ev_action for _, d in other.decisions] == [
        d.ev_action for _, d in one.decisions
    ]
    np.testing.assert_allclose(
        np.asarray(other.perceived), np.asarray(one.perceived), rtol=FLOAT_REL_TOL
    )


def test_an_unknown_engine_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match=r"^protocol\.engine: 'numba' not allowed"):
        with_overrides(load_config(), {"protocol.engine": "numba"})


@pytest.mark.parametrize("command", ["run", "calibrate", "sweep", "reproduce"])
def test_an_unknown_engine_on_the_command_line_exits_2_in_one_line(command, capsys):
    status = main([command, "--engine", "numba", "--config", "x", "--out", "x"])
    error = capsys.readouterr().err
    assert status == 2
    assert error.count("\n") == 1
    assert "--engine" in error and "'highway-env', 'fast'" in error


def test_the_engine_option_sets_protocol_engine(tmp_path):
    rows = []
    for engine in ENGINES:
        out = tmp_path / engine
        args = ["run", "--engine", engine, "--method", "cg-epd", "--episodes", "2"]
        args += ["--scenario", "roundabout", "--out", str(out), "--rrd", "none"]
        assert main([*args, "--workers", "1"]) == 0
        identity = json.loads((out / "identity.json").read_text())
        assert identity["config"]["protocol"]["engine"] == engine
        rows.append(pq.read_table(out / "episodes.parquet"))
    assert rows[0].to_pylist() == rows[1].to_pylist()


def test_the_default_engine_is_the_fast_one():
    """The shipped config and the dataclass agree; the fixed point holds on both
    engines (tests/regression/test_fixed_point.py)."""
    assert load_config().protocol.engine == "fast"
    assert dataclasses.asdict(RunConfig().protocol)["engine"] == "fast"
