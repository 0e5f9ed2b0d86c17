"""The fast engine's early "apart" agrees with highway-env's rectangle test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Obstacle, RoadObject

from repro.engine.fast.collisions import clearly_apart

DT = 1 / 15


def _pairs(rng, n: int, kind=Vehicle):
    """`n` random pairs: a vehicle and a vehicle (or obstacle) near it."""
    for _ in range(n):
        a = Vehicle(None, rng.uniform(-300.0, 300.0, 2), rng.uniform(-math.pi, math.pi))
        a.speed = float(rng.uniform(0.0, 30.0))
        offset = rng.uniform(-9.0, 9.0, 2)
        b = kind(None, a.position + offset, rng.uniform(-math.pi, math.pi))
        if kind is Vehicle:
            b.speed = float(rng.uniform(0.0, 30.0))
        yield a, b


@pytest.mark.parametrize("kind", [Vehicle, Obstacle])
def test_apart_only_where_highway_envs_test_finds_them_apart(kind):
    rng = np.random.default_rng(0)
    answers = {"apart": 0, "left to highway-env": 0}
    for a, b in _pairs(rng, 4000, kind):
        intersecting, will_intersect, _ = RoadObject._is_colliding(a, b, DT)
        if clearly_apart(a, b, DT):
            assert not intersecting and not will_intersect
            answers["apart"] += 1
        else:
            answers["left to highway-env"] += 1
    assert min(answers.values()) > 400, answers


def test_a_pair_apart_now_but_meeting_within_the_step_is_left_to_highway_env():
    """Head-on, 5.5 m between centres, closing at 60 m/s: 4 m in one step."""
    a = Vehicle(None, np.array([0.0, 0.0]), 0.0, 30.0)
    b = Vehicle(None, np.array([5.5, 0.0]), math.pi, 30.0)
    intersecting, will_intersect, _ = RoadObject._is_colliding(a, b, DT)
    assert (intersecting, will_intersect) == (False, True)
    assert not clearly_apart(a, b, DT)


def test_side_by_side_in_two_lanes_is_apart():
    a = Vehicle(None, np.array([10.0, 0.0]), 0.0, 20.0)
    b = Vehicle(None, np.array([11.0, 4.0]), 0.0, 22.0)
    assert clearly_apart(a, b, DT)
    assert RoadObject._is_colliding(a, b, DT)[:2] == (False, False)
