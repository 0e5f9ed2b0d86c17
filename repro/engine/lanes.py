"""Lane queries made cheaper around highway-env's own: a memo of each lane's
`local_coordinates` per exact position, and the closest-lane search pruned
with a lower bound per lane type, over the lanes a vehicle can have reached
(the actors) or over every lane (the traffic, as highway-env searches).

Every answer equals highway-env's (tests/repro/engine/test_lane_search.py,
test_coordinates_memo.py); only the work is less.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable

import numpy as np
from highway_env.road.lane import CircularLane, SineLane, StraightLane
from highway_env.road.road import LaneIndex, RoadNetwork

COORDINATES_MEMO_SIZE = 64  # positions remembered per lane before it starts afresh
_FLOAT64 = np.dtype(np.float64)


def memoise_coordinates(network: RoadNetwork) -> RoadNetwork:
    """Give each lane a memo of `local_coordinates` for the positions it was asked.

    Within a step, the same lane is asked for the same vehicle position several
    times (the lane search, `follow_road`, `steering_control`, the neighbour
    search, the off-road check); the answer is a pure function of the lane and
    the position's exact bits, so a repeated question gets the first answer.
    """
    for roads in network.graph.values():
        for lanes in roads.values():
            for lane in lanes:
                lane.local_coordinates = _memoised(lane.local_coordinates)
    return network


def _memoised(local_coordinates):
    memo: dict[bytes, tuple] = {}

    def coordinates(position):
        if (
            type(position) is not np.ndarray
            or position.dtype is not _FLOAT64
            or position.shape != (2,)
        ):
            return local_coordinates(position)
        key = position.tobytes()
        found = memo.get(key)
        if found is None:
            if len(memo) >= COORDINATES_MEMO_SIZE:
                memo.clear()
            found = memo[key] = local_coordinates(position)
        return found

    return coordinates


TIE_MARGIN_M = 1e-3  # a lane is skipped only if its bound beats the best by this
_REACHABLE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_EVERY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def closest_lane(network: RoadNetwork, current: LaneIndex, position, heading):
    """The lane `Vehicle.on_state_update` would pick among the reachable ones.

    The candidates are the lanes of the current road and of the roads after it,
    in that order; the result is the first minimum of `distance_with_heading`.
    """
    candidates = _reachable(network, current)
    return _first_minimum(
        candidates, _distances(network, candidates, current, position, heading)
    )


def closest_lane_anywhere(network: RoadNetwork, current: LaneIndex, position, heading):
    """`RoadNetwork.get_closest_lane_index`: the first minimum of
    `distance_with_heading` over every lane of the network, in its order, with
    the search started from `current` so that far lanes are skipped."""
    candidates = _every_lane(network)
    distances = _distances(network, candidates, current, position, heading)
    if any(d != d for d in distances.values()):  # NaN: highway-env's argmin decides
        return RoadNetwork.get_closest_lane_index(network, position, heading)
    return _first_minimum(candidates, distances)


def _distances(network, candidates, current, position, heading) -> dict:
    """`distance_with_heading` of `current` and of each candidate (index, lane,
    bound) that can be the closest: a lane whose lower bound (`_lower_bound`)
    exceeds the best distance found, plus a margin far above rounding, cannot
    be that minimum and is skipped."""
    x, y = position.tolist()
    best = network.get_lane(current).distance_with_heading(position, heading)
    distances = {current: best}
    for index, lane, bound in candidates:
        if index == current:
            continue
        if bound is not None and bound(x, y) > best + TIE_MARGIN_M:
            continue
        distance = distances[index] = lane.distance_with_heading(position, heading)
        if distance < best:
            best = distance
    return distances


def _first_minimum(candidates, distances: dict) -> LaneIndex:
    """The first candidate, in their order, at the least of `distances`."""
    if len(distances) == 1:
        return next(iter(distances))
    return min(
        (index for index, _, _ in candidates if index in distances),
        key=distances.__getitem__,
    )


def reachable_indexes(graph: dict, current: LaneIndex) -> list[LaneIndex]:
    """The lanes of the current road, then of the roads after it, in order."""
    _from, _to, _ = current
    roads = [(_from, _to), *((_to, after) for after in graph.get(_to, {}))]
    return [(a, b, i) for a, b in roads for i in range(len(graph[a][b]))]


def lane_indexes(graph: dict) -> list[LaneIndex]:
    """Every lane of a network's graph, in its order (highway-env's search order)."""
    return [
        (_from, _to, i)
        for _from, roads in graph.items()
        for _to, lanes in roads.items()
        for i in range(len(lanes))
    ]


def _reachable(network: RoadNetwork, current: LaneIndex) -> tuple:
    """(index, lane, bound) of every lane of the current road and the next ones."""
    table = _REACHABLE.setdefault(network, {})
    if current not in table:
        indexes = reachable_indexes(network.graph, current)
        table[current] = tuple(
            (index, lane, _lower_bound(lane))
            for index, lane in ((i, network.get_lane(i)) for i in indexes)
        )
    return table[current]


def _every_lane(network: RoadNetwork) -> tuple:
    """(index, lane, bound) of every lane of the network, in its graph's order."""
    if network not in _EVERY:
        _EVERY[network] = tuple(
            (index, lane, _lower_bound(lane))
            for index, lane in (
                (i, network.get_lane(i)) for i in lane_indexes(network.graph)
            )
        )
    return _EVERY[network]


def _lower_bound(lane) -> Callable[[float, float], float] | None:
    """(x, y) -> a lower bound of `lane.distance_with_heading` there (None: none).

    That distance is |r| + the distance beyond the lane's ends + an angle. On a
    straight lane the first two terms are computed directly; on a sine lane,
    from its base line, |r| being at least |r_base| - |amplitude|. On an arc,
    |r| + the distance beyond the ends is at least the distance to the arc: to
    its circle within its angular span, to the nearer end outside it.
    """
    kind = _geometry(lane)
    if kind is None or not (math.isfinite(lane.length) and lane.length > 0.0):
        return None
    if kind is CircularLane:
        (cx, cy), radius = lane.center.tolist(), lane.radius
        start, turn, span = lane.start_phase, lane.direction, lane.length / radius
        (ax, ay), (bx, by) = (lane.position(s, 0.0).tolist() for s in (0, lane.length))

        def arc(x: float, y: float) -> float:
            dx, dy = x - cx, y - cy
            if (turn * (math.atan2(dy, dx) - start)) % math.tau <= span:
                return abs(math.hypot(dx, dy) - radius)
            return min(math.hypot(x - ax, y - ay), math.hypot(x - bx, y - by))

        return arc
    (sx, sy), (ux, uy), length = (
        lane.start.tolist(),
        lane.direction.tolist(),
        lane.length,
    )
    slack = abs(lane.amplitude) if kind is SineLane else 0.0

    def line(x: float, y: float) -> float:
        dx, dy = x - sx, y - sy
        s, r = dx * ux + dy * uy, abs(dy * ux - dx * uy)
        beyond = s - length if s > length else (-s if s < 0.0 else 0.0)
        return max(r - slack, 0.0) + beyond

    return line


def _geometry(lane) -> type | None:
    """The highway-env lane type whose geometry `lane` has (None: another one).
    The fast engine's lanes (`repro.engine.fast.lanes`) subclass them with the
    same geometry."""
    kinds = (StraightLane, SineLane, CircularLane)
    return next((k for k in type(lane).__mro__ if k in kinds), None)
