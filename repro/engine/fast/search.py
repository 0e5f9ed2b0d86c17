"""The fast engine's closest-lane search, compiled with numba.

`Vehicle.on_state_update` asks, every step and for every vehicle, which lane
is closest: the first minimum of `distance_with_heading` over every lane of
the network (`RoadNetwork.get_closest_lane_index`, for the traffic), or over
the lanes of the current road and the roads after it (the actors,
`repro.engine.lanes.closest_lane`). Here the search is one compiled loop over
the network's lane table (`repro.engine.fast.geometry`), with no pruning,
and its argmin is numpy's: the first NaN if there is one, else the first
minimum (tests/repro/engine/test_lane_search.py).
"""

from __future__ import annotations

import numpy as np
from highway_env.road.road import LaneIndex
from numba import njit

from repro.engine.fast.geometry import LaneTable, distance_with_heading
from repro.engine.lanes import reachable_indexes


class LaneSearch:
    """The closest-lane searches over a network's lane table."""

    def __init__(self, lanes: LaneTable, graph: dict):
        self._lanes = lanes
        self._graph = graph
        self._every = np.arange(len(lanes.indexes), dtype=np.int64)
        self._reachable: dict[LaneIndex, np.ndarray] = {}

    def anywhere(self, position, heading: float) -> LaneIndex:
        """`RoadNetwork.get_closest_lane_index(position, heading)`."""
        x, y = position.tolist()
        lanes = self._lanes
        return lanes.indexes[first_closest(lanes.rows, self._every, x, y, heading)]

    def reachable(self, current: LaneIndex, position, heading: float) -> LaneIndex:
        """`repro.engine.lanes.closest_lane(network, current, position, heading)`."""
        candidates = self._reachable.get(current)
        if candidates is None:
            candidates = self._reachable[current] = self._reachable_rows(current)
        x, y = position.tolist()
        lanes = self._lanes
        return lanes.indexes[first_closest(lanes.rows, candidates, x, y, heading)]

    def _reachable_rows(self, current: LaneIndex) -> np.ndarray:
        """Rows of the current road's lanes, then of the roads after it."""
        row = self._lanes.row
        indexes = reachable_indexes(self._graph, current)
        return np.asarray([row[index] for index in indexes], dtype=np.int64)


@njit(cache=True)
def first_closest(rows, candidates, x: float, y: float, heading: float) -> int:
    """The candidate row with the least `distance_with_heading`: `numpy.argmin`'s
    choice (the first NaN, else the first minimum)."""
    best = candidates[0]
    least = distance_with_heading(rows[best], x, y, heading)
    if least != least:
        return best
    for k in range(1, candidates.shape[0]):
        row = candidates[k]
        d = distance_with_heading(rows[row], x, y, heading)
        if d != d:
            return row
        if d < least:
            least, best = d, row
    return best
