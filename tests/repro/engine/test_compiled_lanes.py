"""The compiled lane rows (`repro.engine.fast.geometry`) answer as the fast
lanes do, and the compiled steering as the float one, bit for bit; those
answer as highway-env's (tests/repro/engine/test_fast_engine.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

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
