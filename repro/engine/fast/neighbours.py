"""highway-env's neighbour search (`Road.neighbour_vehicles` without connected
lanes), compiled with numba on a lane row (`repro.engine.fast.geometry`):
the nearest vehicles ahead of and behind a position along a lane, among
those on it (`AbstractLane.on_lane` with a 1 m margin). Ties go to the
later vehicle ahead and the earlier one behind, as in highway-env's loop.
tests/repro/engine/test_compiled_lanes.py checks it against the float version.
"""

from __future__ import annotations

import numpy as np
from highway_env.road.lane import AbstractLane
from numba import njit

from repro.engine.fast.geometry import local_coordinates

VEHICLE_LENGTH = AbstractLane.VEHICLE_LENGTH
MARGIN_M = 1.0  # neighbour_vehicles' on-lane margin


@njit(cache=True)
def front_and_rear(
    rows: np.ndarray, lane: int, x: float, y: float, others: np.ndarray
) -> tuple[int, int]:
    """Indexes into `others` ((n, 2) positions) of the vehicle ahead of (x, y)
    along lane row `lane` of `rows` and of the one behind (-1: none)."""
    row = rows[lane]
    length, half_width = row[1], row[2] / 2
    s = local_coordinates(row, x, y)[0]
    front, rear = -1, -1
    s_front, s_rear = 0.0, 0.0
    for k in range(others.shape[0]):
        s_v, lat_v = local_coordinates(row, others[k, 0], others[k, 1])
        if not (
            abs(lat_v) <= half_width + MARGIN_M
            and -VEHICLE_LENGTH <= s_v < length + VEHICLE_LENGTH
        ):
            continue
        if s <= s_v and (front < 0 or s_v <= s_front):
            front, s_front = k, s_v
        if s_v < s and (rear < 0 or s_v > s_rear):
            rear, s_rear = k, s_v
    return front, rear
