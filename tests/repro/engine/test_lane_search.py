"""The actors' and the traffic's lane searches, pruned (`repro.engine.lanes`)
and compiled (`repro.engine.fast.search`), pick the lane highway-env's
closest-lane rule picks."""

from __future__ import annotations

import numpy as np
import pytest
from highway_env.road.lane import PolyLaneFixedWidth, StraightLane
from highway_env.road.road import RoadNetwork

from repro.engine.fast.lanes import fast_network
from repro.engine.lanes import closest_lane, closest_lane_anywhere
from repro.scenarios import SCENARIO_CLASSES


def _reference(network, current, position, heading):
    """The unpruned rule: first minimum of `distance_with_heading` over the lanes
    of the current road and of the roads after it."""
    _from, _to, _ = current
    graph = network.graph
    candidates = [(_from, _to, i) for i in range(len(graph[_from][_to]))]
    for after, lanes in graph.get(_to, {}).items():
        candidates += [(_to, after, i) for i in range(len(lanes))]
    return min(
        candidates,
        key=lambda index: network.get_lane(index).distance_with_heading(
            position, heading
        ),
    )


def _indexes(network) -> list:
    """Every lane index of `network`, in its graph's order."""
    return [
        (a, b, i)
        for a, roads in network.graph.items()
        for b, lanes in roads.items()
        for i in range(len(lanes))
    ]


@pytest.mark.parametrize("scenario", sorted(SCENARIO_CLASSES))
def test_the_pruned_search_agrees_with_the_full_one(scenario):
    network = SCENARIO_CLASSES[scenario].make_network()
    rng = np.random.default_rng(0)
    indexes = _indexes(network)
    checked = 0
    for current in indexes:
        lane = network.get_lane(current)
        for _ in range(150):
            s = rng.uniform(-15.0, lane.length + 15.0)
            r = rng.uniform(-10.0, 10.0)
            position = np.asarray(lane.position(s, r), dtype=float)
            heading = lane.heading_at(s) + rng.normal(0.0, 0.6)
            expected = _reference(network, current, position, heading)
            assert closest_lane(network, current, position, heading) == expected
            checked += 1
    assert checked == 150 * len(indexes)


@pytest.mark.parametrize("engine", ["highway-env", "fast"])
@pytest.mark.parametrize("scenario", sorted(SCENARIO_CLASSES))
def test_the_pruned_search_of_the_whole_network_is_highway_envs(scenario, engine):
    """Started from any lane, it returns `get_closest_lane_index`'s answer, at
    random points near every lane (on both engines' lanes)."""
    network = SCENARIO_CLASSES[scenario].make_network()
    if engine == "fast":
        network = fast_network(network)
    rng = np.random.default_rng(1)
    indexes = _indexes(network)
    for near in indexes:
        lane = network.get_lane(near)
        for _ in range(40):
            s = rng.uniform(-15.0, lane.length + 15.0)
            position = np.asarray(lane.position(s, rng.uniform(-10.0, 10.0)), float)
            heading = lane.heading_at(s) + rng.normal(0.0, 0.6)
            expected = network.get_closest_lane_index(position, heading)
            start = indexes[rng.integers(len(indexes))]
            assert closest_lane_anywhere(network, start, position, heading) == expected


def _near(lane, rng):
    """A random position near `lane` and a heading near its own there."""
    s = rng.uniform(-15.0, lane.length + 15.0)
    position = np.asarray(lane.position(s, rng.uniform(-10.0, 10.0)), float)
    return position, float(lane.heading_at(s) + rng.normal(0.0, 0.6))


@pytest.mark.parametrize("scenario", sorted(SCENARIO_CLASSES))
def test_the_compiled_searches_are_highway_envs(scenario):
    """`anywhere` is `get_closest_lane_index`; `reachable` is the closest-lane
    rule over the current road and the roads after it."""
    network = SCENARIO_CLASSES[scenario].make_network()
    fast = fast_network(network)
    rng = np.random.default_rng(3)
    indexes = _indexes(network)
    for near in indexes:
        for _ in range(40):
            position, heading = _near(network.get_lane(near), rng)
            expected = network.get_closest_lane_index(position, heading)
            assert fast.search.anywhere(position, heading) == expected
            current = indexes[rng.integers(len(indexes))]
            expected = _reference(network, current, position, heading)
            assert fast.search.reachable(current, position, heading) == expected


def test_a_nan_position_gets_highway_envs_answer():
    network = SCENARIO_CLASSES["merging"].make_network()
    position = np.array([np.nan, 0.0])
    expected = network.get_closest_lane_index(position, 0.0)
    assert closest_lane_anywhere(network, ("b", "c", 1), position, 0.0) == expected
    fast = fast_network(network)
    assert fast.search.anywhere(position, 0.0) == expected
    current = ("b", "c", 1)
    expected = closest_lane(network, current, position, 0.0)
    assert fast.search.reachable(current, position, 0.0) == expected


def test_a_network_with_another_lane_type_is_searched_in_python():
    network = RoadNetwork()
    network.add_lane("a", "b", StraightLane([0.0, 0.0], [100.0, 0.0]))
    network.add_lane(
        "b", "c", PolyLaneFixedWidth([(100.0, 0.0), (150.0, 5.0), (200.0, 5.0)])
    )
    assert fast_network(network).search is None
    only_fast = RoadNetwork()
    only_fast.add_lane("a", "b", StraightLane([0.0, 0.0], [100.0, 0.0]))
    assert fast_network(only_fast).search is not None


def test_a_tie_goes_to_the_first_lane_in_order():
    network = SCENARIO_CLASSES["merging"].make_network()
    # Halfway between the two main lanes, heading along them: both are 2 m off.
    current = ("a", "b", 1)
    lanes = [network.get_lane(("a", "b", i)) for i in (0, 1)]
    position = 0.5 * (lanes[0].position(50.0, 0.0) + lanes[1].position(50.0, 0.0))
    heading = lanes[0].heading_at(50.0)
    assert _reference(network, current, position, heading) == ("a", "b", 0)
    assert closest_lane(network, current, position, heading) == ("a", "b", 0)
    assert closest_lane_anywhere(network, current, position, heading) == ("a", "b", 0)
    fast = fast_network(network).search
    assert fast.anywhere(position, heading) == ("a", "b", 0)
    assert fast.reachable(current, position, heading) == ("a", "b", 0)
