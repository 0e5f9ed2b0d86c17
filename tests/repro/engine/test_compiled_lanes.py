"""The compiled lane rows (`repro.engine.fast.geometry`) answer as the fast
lanes do, and the compiled steering and neighbour search as the float ones,
bit for bit; those answer as highway-env's (tests/repro/engine/test_fast_engine.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from highway_env.vehicle.objects import Obstacle

from repro.engine.fast import geometry
from repro.engine.fast.lanes import fast_network, wrap_to_pi
from repro.engine.fast.vehicles import FastIDMVehicle, FastRoad
from repro.scenarios import SCENARIO_CLASSES


@pytest.mark.parametrize("scenario", sorted(SCENARIO_CLASSES))
def test_every_lane_row_answers_as_its_lane_bit_for_bit(scenario):
    """At random points and headings near every lane (headings also a turn
    away and far out): `local_coordinates`, `heading_at` and
    `distance_with_heading`."""
    network = fast_network(SCENARIO_CLASSES[scenario].make_network())
    table = network.table
    rng = np.random.default_rng(2)
    for index, row in zip(table.indexes, table.rows, strict=True):
        lane = network.get_lane(index)
        assert np.array_equal(row, geometry.lane_row(lane))
        for _ in range(60):
            s = rng.uniform(-15.0, lane.length + 15.0)
            position = np.asarray(lane.position(s, rng.uniform(-10.0, 10.0)), float)
            heading = lane.heading_at(s) + rng.normal(0.0, 0.6)
            heading += rng.choice([0.0, -2 * math.pi, 9.0])
            x, y = position.tolist()
            assert geometry.local_coordinates(row, x, y) == lane.local_coordinates(
                position
            )
            assert geometry.heading_at(row, s) == lane.heading_at(s)
            expected = lane.distance_with_heading(position, heading)
            assert geometry.distance_with_heading(row, x, y, heading) == expected


def test_wrap_to_pi_is_pythons_on_both_signs_and_far_out():
    angles = np.random.default_rng(3).normal(0.0, 30.0, 2000).tolist()
    for angle in [*angles, -math.pi, math.pi, 0.0, -0.0, 1e9]:
        assert geometry.wrap_to_pi(angle) == wrap_to_pi(angle)


@pytest.mark.parametrize("scenario", sorted(SCENARIO_CLASSES))
def test_the_compiled_steering_is_the_float_one_bit_for_bit(scenario):
    """From random states near every lane (slow and fast, far off the lane,
    heading astray), the compiled steering angle towards it is the float
    version's, itself highway-env's (test_fast_engine.py)."""
    network = fast_network(SCENARIO_CLASSES[scenario].make_network())
    road = FastRoad(network)
    rng = np.random.default_rng(4)
    clipped = 0
    for index in network.table.indexes:
        lane = network.get_lane(index)
        for _ in range(40):
            s = rng.uniform(-5.0, lane.length + 5.0)
            position = lane.position(s, rng.uniform(-8.0, 8.0))
            heading = float(lane.heading_at(s) + rng.normal(0.0, 0.8))
            speed = float(rng.choice([rng.uniform(-0.02, 0.02), rng.uniform(0, 25)]))
            vehicle = FastIDMVehicle(road, position, heading, speed)
            expected = vehicle.steering_control_on_floats(index)
            assert vehicle.steering_control(index) == expected
            clipped += abs(expected) == vehicle.MAX_STEERING_ANGLE
    assert clipped > 10


@pytest.mark.parametrize("scenario", sorted(SCENARIO_CLASSES))
def test_the_compiled_neighbour_search_is_the_float_one(scenario):
    """On random roads of eight vehicles and an obstacle, some of them level
    with each other, the vehicles ahead and behind along every lane are the
    float search's, itself highway-env's (test_fast_engine.py)."""
    network = fast_network(SCENARIO_CLASSES[scenario].make_network())
    indexes = network.table.indexes
    rng = np.random.default_rng(5)
    found = 0
    for _ in range(15):
        road = FastRoad(network)
        for _ in range(8):
            lane = network.get_lane(indexes[rng.integers(len(indexes))])
            s = float(rng.uniform(-3.0, lane.length + 3.0))
            position = lane.position(s, rng.uniform(-3.0, 3.0))
            road.vehicles.append(FastIDMVehicle(road, position, 0.0, 10.0))
        twin = road.vehicles[-1]
        road.vehicles.append(FastIDMVehicle(road, twin.position.copy(), 0.0, 10.0))
        road.objects.append(Obstacle(road, road.vehicles[0].position + 2.0))
        for vehicle in road.vehicles:
            vehicle.lane_index = network.search.anywhere(vehicle.position, 0.0)
            for index in [None, *indexes]:
                expected = road.neighbour_vehicles_on_floats(vehicle, index)
                got = road.neighbour_vehicles(vehicle, index)
                assert got[0] is expected[0] and got[1] is expected[1]
                found += sum(v is not None for v in expected)
    assert found > 1000
