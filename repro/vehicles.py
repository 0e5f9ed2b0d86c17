"""Vehicles of an episode: highway-env's IDM vehicle driven by a behaviour.

A behaviour decides two things each simulation step: the target lane and the
longitudinal acceleration. Steering is highway-env's own lane-following
controller (`ControlledVehicle.steering_control`), car following is its IDM
(`IDMVehicle.acceleration`), speed tracking its proportional controller
(`ControlledVehicle.speed_control`); nothing here re-implements them.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from highway_env.road.lane import CircularLane, SineLane, StraightLane
from highway_env.road.road import LaneIndex, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import RoadObject


def _clip(value: float, bound: float) -> float:
    """`value` limited to [-bound, bound] (a scalar: cheaper than numpy.clip)."""
    return max(-bound, min(bound, float(value)))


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


def closest_lane(network: RoadNetwork, current: LaneIndex, position, heading):
    """The lane `Vehicle.on_state_update` would pick among the reachable ones.

    The candidates are the lanes of the current road and of the roads after it,
    in that order; the result is the first minimum of `distance_with_heading`.
    A lane whose lower bound (`_lower_bound`) exceeds the best distance found,
    plus a margin far above rounding, cannot be that minimum and is skipped.
    """
    candidates = _reachable(network, current)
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
    if len(distances) == 1:
        return current
    return min(
        (index for index, _, _ in candidates if index in distances),
        key=distances.__getitem__,
    )


def _reachable(network: RoadNetwork, current: LaneIndex) -> tuple:
    """(index, lane, bound) of every lane of the current road and the next ones."""
    table = _REACHABLE.setdefault(network, {})
    if current not in table:
        _from, _to, _ = current
        graph = network.graph
        indexes = [(_from, _to, i) for i in range(len(graph[_from][_to]))]
        for after, lanes in graph.get(_to, {}).items():
            indexes += [(_to, after, i) for i in range(len(lanes))]
        lanes = [network.get_lane(index) for index in indexes]
        table[current] = tuple(
            (index, lane, _lower_bound(lane))
            for index, lane in zip(indexes, lanes, strict=True)
        )
    return table[current]


def _lower_bound(lane) -> Callable[[float, float], float] | None:
    """(x, y) -> a lower bound of `lane.distance_with_heading` there (None: none).

    That distance is |r| + the distance beyond the lane's ends + an angle. On a
    straight lane the first two terms are computed directly; on a sine lane,
    from its base line, |r| being at least |r_base| - |amplitude|. On an arc,
    |r| + the distance beyond the ends is at least the distance to the arc: to
    its circle within its angular span, to the nearer end outside it.
    """
    kind = type(lane)
    if kind not in (StraightLane, SineLane, CircularLane) or not (
        math.isfinite(lane.length) and lane.length > 0.0
    ):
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


class ActorVehicle(IDMVehicle):
    """An `IDMVehicle` whose lane and acceleration come from `self.behaviour`.

    It never reverses: its speed is clipped at zero after each integration step.
    """

    def __init__(self, road, position, heading: float, speed: float, behaviour):
        super().__init__(road, position, heading, speed, enable_lane_change=False)
        self.behaviour = behaviour
        self.target_speed = speed

    def act(self, action=None) -> None:
        if isinstance(self.behaviour, Stock):
            self.enable_lane_change = self.behaviour.lane_changes
            IDMVehicle.act(self)
            return
        if self.crashed:
            return
        self.follow_road()
        lane = self.behaviour.target_lane(self)
        if lane is not None:
            self.target_lane_index = lane
        steering = _clip(
            self.steering_control(self.target_lane_index), self.MAX_STEERING_ANGLE
        )
        acceleration = _clip(self.behaviour.acceleration(self), self.ACC_MAX)
        Vehicle.act(self, {"steering": steering, "acceleration": acceleration})

    def step(self, dt: float) -> None:
        super().step(dt)
        if self.speed < 0.0:
            self.speed = 0.0

    def on_state_update(self) -> None:
        """Update the current lane, searching only the lanes it can have reached.

        highway-env scans every lane of the network each step; an actor can only
        be on its current road, a side lane of it, or a road that follows it, so
        the same closest-lane rule (`distance_with_heading`, first minimum in
        that order) runs over those (`closest_lane`).
        """
        network = self.road.network
        self.lane_index = closest_lane(
            network, self.lane_index, self.position, self.heading
        )
        self.lane = network.get_lane(self.lane_index)

    def handle_collisions(self, other: RoadObject, dt: float = 0) -> None:
        """highway-env's collision check, skipped when its own first test is sure
        to find the two apart: it compares the centres' distance with the two
        half-diagonals plus this step's travel, and that distance is at least
        the larger coordinate difference."""
        reach = (self.diagonal + other.diagonal) / 2 + self.speed * dt
        (x, y), (u, v) = self.position.tolist(), other.position.tolist()
        if abs(u - x) > reach or abs(v - y) > reach:
            return
        super().handle_collisions(other, dt)

    def front_in_lane(self) -> RoadObject | None:
        """The vehicle or obstacle ahead in the current lane (highway-env's lookup)."""
        return self.road.neighbour_vehicles(self, self.lane_index)[0]


@dataclass(frozen=True)
class Stock:
    """Hand the vehicle to highway-env's own `IDMVehicle.act`: IDM car following
    and, with `lane_changes`, MOBIL lane changes, with highway-env's parameters."""

    lane_changes: bool


@dataclass
class Hold:
    """Track a speed, blind to everyone else; optionally change into `lane`."""

    speed_mps: float
    lane: Callable[[ActorVehicle], LaneIndex | None] = lambda vehicle: None

    def target_lane(self, vehicle: ActorVehicle) -> LaneIndex | None:
        return self.lane(vehicle)

    def acceleration(self, vehicle: ActorVehicle) -> float:
        return vehicle.speed_control(self.speed_mps)


@dataclass
class YieldTo:
    """Keep behind `leader` (a vehicle or a stop marker) until `clear()`, then go on.

    While not clear, the IDM acceleration towards `leader`, projected onto the
    vehicle's lane, caps the car-following acceleration at `yield_speed_mps`;
    once clear (checked each step, never revoked) the vehicle takes the lane
    `lane_when_clear` gives and follows by IDM at `resume_speed_mps`.
    """

    leader: RoadObject
    yield_speed_mps: float
    resume_speed_mps: float
    clear: Callable[[], bool]
    lane_when_clear: Callable[[ActorVehicle], LaneIndex | None] = lambda vehicle: None
    released: bool = False

    def target_lane(self, vehicle: ActorVehicle) -> LaneIndex | None:
        if not self.released and self.clear():
            self.released = True
        return self.lane_when_clear(vehicle) if self.released else None

    def acceleration(self, vehicle: ActorVehicle) -> float:
        if self.released:
            vehicle.target_speed = self.resume_speed_mps
            return vehicle.acceleration(vehicle, vehicle.front_in_lane())
        vehicle.target_speed = self.yield_speed_mps
        return behind_both(vehicle, vehicle.front_in_lane(), self.leader)


@dataclass
class ReactTo:
    """IDM car following that also treats `other` as a leader while `active()`."""

    other: RoadObject
    speed_mps: float
    active: Callable[[], bool]

    def target_lane(self, vehicle: ActorVehicle) -> LaneIndex | None:
        return None

    def acceleration(self, vehicle: ActorVehicle) -> float:
        vehicle.target_speed = self.speed_mps
        front = vehicle.front_in_lane()
        if self.active():
            return behind_both(vehicle, front, self.other)
        return vehicle.acceleration(vehicle, front)


def behind_both(vehicle: ActorVehicle, front, leader: RoadObject) -> float:
    """min(IDM acceleration behind `front`, IDM acceleration behind `leader`).

    With no `front`, highway-env's IDM gives its free-road term, and behind
    `leader` that same term minus a gap term that is >= 0: the second is the
    minimum (equal or below) unless it is NaN, so the first is not computed.
    """
    behind_leader = vehicle.acceleration(vehicle, leader)
    if front is None and behind_leader == behind_leader:
        return behind_leader
    return min(vehicle.acceleration(vehicle, front), behind_leader)
