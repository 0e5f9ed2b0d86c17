"""highway-env's straight, sine and circular lanes as rows of one table, and
their queries compiled with numba.

`local_coordinates`, `heading_at` and `distance_with_heading` do the IEEE
operations of `repro.engine.fast.lanes` (and so of highway-env's lanes) in
the same order: numba without fast-math neither reorders nor fuses them, and
its sin, cos, atan and atan2 are libm's, as `math`'s are. They are tested bit
for bit (tests/repro/engine/test_compiled_lanes.py).
"""

from __future__ import annotations

import math

import numpy as np
from highway_env.road.lane import CircularLane, SineLane
from highway_env.road.road import LaneIndex, RoadNetwork
from numba import njit

from repro.engine.lanes import lane_indexes

STRAIGHT, SINE, CIRCLE = 0.0, 1.0, 2.0  # a row's kind, its first column
_PI = math.pi
_TAU = 2 * math.pi
_UNUSED = (0.0,) * 5  # a circle's last columns


def lane_row(lane) -> list[float]:
    """A straight, sine or circular lane as one row: kind, length, width, then
    its geometry. Straight and sine: start x, y, direction x, y, lateral
    direction x, y, heading, amplitude, pulsation, phase (zeros if straight).
    Circle: centre x, y, radius, start phase, direction, then zeros."""
    head = [float(lane.length), float(lane.width)]
    if isinstance(lane, CircularLane):
        circle = (lane.radius, lane.start_phase, lane.direction)
        return [CIRCLE, *head, *lane.center.tolist(), *map(float, circle), *_UNUSED]
    sine = isinstance(lane, SineLane)
    wave = (lane.amplitude, lane.pulsation, lane.phase) if sine else (0.0,) * 3
    return [
        SINE if sine else STRAIGHT,
        *head,
        *lane.start.tolist(),
        *lane.direction.tolist(),
        *lane.direction_lateral.tolist(),
        float(lane.heading),
        *map(float, wave),
    ]


class LaneTable:
    """Every lane of a network, in its graph's order, as a row (`lane_row`)."""

    def __init__(self, network: RoadNetwork):
        """`network`'s lanes must all be straight, sine or circular lanes with
        highway-env's geometry."""
        self.indexes: list[LaneIndex] = lane_indexes(network.graph)
        self.rows = np.asarray(
            [lane_row(network.get_lane(index)) for index in self.indexes],
            dtype=np.float64,
        )
        self.row = {index: k for k, index in enumerate(self.indexes)}


@njit(cache=True)
def wrap_to_pi(x: float) -> float:
    """`highway_env.utils.wrap_to_pi` (Python's float modulo, as numba's is)."""
    return ((x + _PI) % _TAU) - _PI


@njit(cache=True)
def local_coordinates(lane: np.ndarray, x: float, y: float) -> tuple[float, float]:
    """The lane type's `local_coordinates((x, y))` of a lane row."""
    if lane[0] == CIRCLE:
        cx, cy, radius, start, direction = lane[3], lane[4], lane[5], lane[6], lane[7]
        dx, dy = x - cx, y - cy
        phi = start + wrap_to_pi(math.atan2(dy, dx) - start)
        r = math.sqrt(dx * dx + dy * dy)
        return direction * (phi - start) * radius, direction * (radius - r)
    dx, dy = x - lane[3], y - lane[4]
    s = dx * lane[5] + dy * lane[6]
    r = dx * lane[7] + dy * lane[8]
    if lane[0] == SINE:
        r = r - lane[10] * math.sin(lane[11] * s + lane[12])
    return s, r


@njit(cache=True)
def heading_at(lane: np.ndarray, longitudinal: float) -> float:
    """The lane type's `heading_at(longitudinal)` of a lane row."""
    if lane[0] == CIRCLE:
        radius, start, direction = lane[5], lane[6], lane[7]
        phi = direction * longitudinal / radius + start
        return phi + _PI / 2 * direction
    heading = lane[9]
    if lane[0] == SINE:
        amplitude, pulsation, phase = lane[10], lane[11], lane[12]
        return heading + math.atan(
            amplitude * pulsation * math.cos(pulsation * longitudinal + phase)
        )
    return heading


@njit(cache=True)
def distance_with_heading(lane: np.ndarray, x: float, y: float, heading: float):
    """`AbstractLane.distance_with_heading((x, y), heading)` of a lane row."""
    s, r = local_coordinates(lane, x, y)
    angle = abs(wrap_to_pi(heading - heading_at(lane, s)))
    length = lane[1]
    beyond_end = s - length if s - length > 0.0 else 0.0
    before_start = 0.0 - s if 0.0 - s > 0.0 else 0.0
    return abs(r) + beyond_end + before_start + 1.0 * angle
