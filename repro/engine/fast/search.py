"""The fast engine's closest-lane search, compiled with numba.

`Vehicle.on_state_update` asks, every step and for every vehicle, which lane
is closest: the first minimum of `distance_with_heading` over every lane of
the network (`RoadNetwork.get_closest_lane_index`, for the traffic), or over
the lanes of the current road and the roads after it (the actors,
`repro.engine.lanes.closest_lane`). Here each straight, sine and circular lane
is one row of a table, built once per network, and the search is one compiled
loop over it with no pruning.

`distance_with_heading` does the IEEE operations of `repro.engine.fast.lanes`
(and so of highway-env's lanes), in the same order: numba without fast-math
neither reorders nor fuses them, and its sin, cos, atan and atan2 are libm's,
as `math`'s are. The argmin is numpy's: the first NaN if there is one, else
the first minimum. Both are tested bit for bit
(tests/repro/engine/test_compiled_search.py).
"""

from __future__ import annotations

import math

import numpy as np
from highway_env.road.lane import CircularLane, SineLane
from highway_env.road.road import LaneIndex, RoadNetwork
from numba import njit

STRAIGHT, SINE, CIRCLE = 0.0, 1.0, 2.0  # a row's kind, its first column
_PI = math.pi
_TAU = 2 * math.pi
_UNUSED = (0.0,) * 5  # a circle's last columns


def lane_row(lane) -> list[float]:
    """A straight, sine or circular lane as one row: kind, length, then its
    geometry. Straight and sine: start x, y, direction x, y, lateral direction
    x, y, heading, amplitude, pulsation, phase (zeros if straight). Circle:
    centre x, y, radius, start phase, direction, then zeros."""
    head = [float(lane.length)]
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


class LaneSearch:
    """The closest-lane searches of one network: its lanes as a table, every
    lane in the graph's order, and each lane's reachable lanes."""

    def __init__(self, network: RoadNetwork):
        """`network`'s lanes must all be straight, sine or circular lanes with
        highway-env's geometry."""
        self._graph = network.graph
        self._indexes = [
            (_from, _to, i)
            for _from, roads in network.graph.items()
            for _to, lanes in roads.items()
            for i in range(len(lanes))
        ]
        self._table = np.asarray(
            [lane_row(network.get_lane(index)) for index in self._indexes],
            dtype=np.float64,
        )
        self._row = {index: k for k, index in enumerate(self._indexes)}
        self._every = np.arange(len(self._indexes), dtype=np.int64)
        self._reachable: dict[LaneIndex, np.ndarray] = {}

    def anywhere(self, position, heading: float) -> LaneIndex:
        """`RoadNetwork.get_closest_lane_index(position, heading)`."""
        x, y = position.tolist()
        return self._indexes[first_closest(self._table, self._every, x, y, heading)]

    def reachable(self, current: LaneIndex, position, heading: float) -> LaneIndex:
        """`repro.engine.lanes.closest_lane(network, current, position, heading)`."""
        candidates = self._reachable.get(current)
        if candidates is None:
            candidates = self._reachable[current] = self._reachable_rows(current)
        x, y = position.tolist()
        return self._indexes[first_closest(self._table, candidates, x, y, heading)]

    def _reachable_rows(self, current: LaneIndex) -> np.ndarray:
        """Rows of the current road's lanes, then of the roads after it."""
        _from, _to, _ = current
        graph = self._graph
        roads = [(_from, _to), *((_to, after) for after in graph.get(_to, {}))]
        return np.asarray(
            [self._row[(a, b, i)] for a, b in roads for i in range(len(graph[a][b]))],
            dtype=np.int64,
        )


@njit(cache=True)
def wrap_to_pi(x: float) -> float:
    """`highway_env.utils.wrap_to_pi` (Python's float modulo, as numba's is)."""
    return ((x + _PI) % _TAU) - _PI


@njit(cache=True)
def distance_with_heading(lane: np.ndarray, x: float, y: float, heading: float):
    """`AbstractLane.distance_with_heading((x, y), heading)` of a lane row
    (`lane_row`), with each lane type's `local_coordinates` and `heading_at`."""
    kind, length = lane[0], lane[1]
    if kind == CIRCLE:
        cx, cy, radius, start, direction = lane[2], lane[3], lane[4], lane[5], lane[6]
        dx, dy = x - cx, y - cy
        phi = start + wrap_to_pi(math.atan2(dy, dx) - start)
        s = direction * (phi - start) * radius
        r = direction * (radius - math.sqrt(dx * dx + dy * dy))
        along = direction * s / radius + start + _PI / 2 * direction
    else:
        dx, dy = x - lane[2], y - lane[3]
        s = dx * lane[4] + dy * lane[5]
        r = dx * lane[6] + dy * lane[7]
        along = lane[8]
        if kind == SINE:
            amplitude, pulsation, phase = lane[9], lane[10], lane[11]
            r = r - amplitude * math.sin(pulsation * s + phase)
            along = along + math.atan(
                amplitude * pulsation * math.cos(pulsation * s + phase)
            )
    angle = abs(wrap_to_pi(heading - along))
    beyond_end = s - length if s - length > 0.0 else 0.0
    before_start = 0.0 - s if 0.0 - s > 0.0 else 0.0
    return abs(r) + beyond_end + before_start + 1.0 * angle


@njit(cache=True)
def first_closest(table, candidates, x: float, y: float, heading: float) -> int:
    """The candidate row with the least `distance_with_heading`: `numpy.argmin`'s
    choice (the first NaN, else the first minimum)."""
    best = candidates[0]
    least = distance_with_heading(table[best], x, y, heading)
    if least != least:
        return best
    for k in range(1, candidates.shape[0]):
        row = candidates[k]
        d = distance_with_heading(table[row], x, y, heading)
        if d != d:
            return row
        if d < least:
            least, best = d, row
    return best
