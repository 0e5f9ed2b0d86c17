"""highway-env's vehicle models with their per-step arithmetic on floats, and
three of them compiled where the network has a lane table.

The kinematic bicycle (`Vehicle.step`), the traffic's `IDMVehicle.act` and
lane search (`Vehicle.on_state_update`), the lane-following and speed control
(`ControlledVehicle.steering_control`), IDM (`IDMVehicle.acceleration`,
`desired_gap`), the neighbour search (`Road.neighbour_vehicles`) and the
collision pre-check (`RoadObject._is_colliding`'s distance test) perform the
same IEEE operations in the same order as highway-env's, on Python floats
instead of two-element arrays (see `repro.engine.fast.lanes` for why the two
agree). The lane search, the steering control and the neighbour search call
their compiled versions (`search`, `control`, `neighbours`) on the network's
lane table, and keep the float ones for a network without one. The rectangle
test behind the pre-check is highway-env's, skipped only when its answer is
sure to be "apart" (`repro.engine.fast.collisions`). Everything else, MOBIL
among it, is highway-env's own code, run on these faster parts.
"""

from __future__ import annotations

import math

import numpy as np
from highway_env.road.road import Road
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.kinematics import Vehicle
from highway_env.vehicle.objects import Landmark

from repro.engine.actors import ActorVehicle
from repro.engine.fast.collisions import clearly_apart
from repro.engine.fast.control import steering_control as compiled_steering_control
from repro.engine.fast.lanes import wrap_to_pi, xy
from repro.engine.fast.neighbours import front_and_rear
from repro.engine.lanes import closest_lane_anywhere

_EPS = 1e-2  # highway_env.utils.not_zero's
_QUARTER = math.pi / 4  # steering_control's bound on the heading command


def not_zero(x: float) -> float:
    """`highway_env.utils.not_zero` on a float."""
    if abs(x) > _EPS:
        return x
    return _EPS if x >= 0 else -_EPS


def clip(x: float, low: float, high: float) -> float:
    """`numpy.clip` on a float."""
    return low if x < low else (high if x > high else x)


class FastIDMVehicle(IDMVehicle):
    """highway-env's `IDMVehicle` (the background traffic) with its per-step
    methods on floats."""

    def act(self, action=None) -> None:
        """`IDMVehicle.act` (MOBIL, steering, IDM behind the current and the
        target lane's leaders) with its two clips on floats."""
        if self.crashed:
            return
        self.follow_road()
        if self.enable_lane_change:
            self.change_lane_policy()
        bound = self.MAX_STEERING_ANGLE
        steering = clip(self.steering_control(self.target_lane_index), -bound, bound)
        front, rear = self.road.neighbour_vehicles(self, self.lane_index)
        acceleration = self.acceleration(self, front, rear)
        if self.lane_index != self.target_lane_index:
            front, rear = self.road.neighbour_vehicles(self, self.target_lane_index)
            acceleration = min(acceleration, self.acceleration(self, front, rear))
        acceleration = clip(acceleration, -self.ACC_MAX, self.ACC_MAX)
        Vehicle.act(self, {"steering": steering, "acceleration": acceleration})

    def on_state_update(self) -> None:
        """`Vehicle.on_state_update`: the closest lane of the whole network,
        searched compiled (`FastNetwork.search`) or pruned
        (`closest_lane_anywhere`)."""
        road = self.road
        if not road:
            return
        network = road.network
        search = network.search
        if search is not None:
            self.lane_index = search.anywhere(self.position, self.heading)
        else:
            self.lane_index = closest_lane_anywhere(
                network, self.lane_index, self.position, self.heading
            )
        self.lane = network.get_lane(self.lane_index)
        if road.record_history:
            self.history.appendleft(self.create_from(self))

    def step(self, dt: float) -> None:
        """`IDMVehicle.step`: the timer, then `Vehicle.step`."""
        self.timer += dt
        self.clip_actions()
        action = self.action
        beta = math.atan(1 / 2 * math.tan(action["steering"]))
        speed, heading = self.speed, self.heading
        position = self.position
        x, y = position.tolist()
        position[0] = x + speed * math.cos(heading + beta) * dt
        position[1] = y + speed * math.sin(heading + beta) * dt
        if self.impact is not None:
            position += self.impact
            self.crashed = True
            self.impact = None
        self.heading = heading + speed * math.sin(beta) / (self.LENGTH / 2) * dt
        self.speed = speed + action["acceleration"] * dt
        self.on_state_update()

    def steering_control(self, target_lane_index) -> float:
        """`ControlledVehicle.steering_control`, compiled on the network's lane
        table (`repro.engine.fast.control`) or on floats."""
        table = self.road.network.table
        if table is None:
            return self.steering_control_on_floats(target_lane_index)
        x, y = self.position.tolist()
        return compiled_steering_control(
            table.rows,
            table.row[target_lane_index],
            x,
            y,
            self.heading,
            self.speed,
            self.TAU_PURSUIT,
            self.KP_LATERAL,
            self.KP_HEADING,
            self.LENGTH,
            self.MAX_STEERING_ANGLE,
        )

    def steering_control_on_floats(self, target_lane_index) -> float:
        """`ControlledVehicle.steering_control` on floats."""
        lane = self.road.network.get_lane(target_lane_index)
        s, r = lane.local_coordinates(self.position)
        speed = self.speed
        future_heading = lane.heading_at(s + speed * self.TAU_PURSUIT)
        lateral_speed_command = -self.KP_LATERAL * r
        heading_command = math.asin(
            clip(lateral_speed_command / not_zero(speed), -1, 1)
        )
        heading_ref = future_heading + clip(heading_command, -_QUARTER, _QUARTER)
        heading_rate_command = self.KP_HEADING * wrap_to_pi(heading_ref - self.heading)
        slip_angle = math.asin(
            clip(self.LENGTH / 2 / not_zero(speed) * heading_rate_command, -1, 1)
        )
        steering_angle = math.atan(2 * math.tan(slip_angle))
        bound = self.MAX_STEERING_ANGLE
        return float(clip(steering_angle, -bound, bound))

    def acceleration(self, ego_vehicle, front_vehicle=None, rear_vehicle=None):
        if not ego_vehicle or not isinstance(ego_vehicle, Vehicle):
            return 0
        target = getattr(ego_vehicle, "target_speed", 0)
        lane = ego_vehicle.lane
        if lane and lane.speed_limit is not None:
            target = clip(target, 0, lane.speed_limit)
        acceleration = self.COMFORT_ACC_MAX * (
            1 - (max(ego_vehicle.speed, 0) / abs(not_zero(target))) ** self.DELTA
        )
        if front_vehicle:
            d = ego_vehicle.lane_distance_to(front_vehicle)
            acceleration -= (
                self.COMFORT_ACC_MAX
                * (self.desired_gap(ego_vehicle, front_vehicle) / not_zero(d)) ** 2
            )
        return acceleration

    def desired_gap(self, ego_vehicle, front_vehicle=None, projected=True) -> float:
        speed = ego_vehicle.speed
        ab = -self.COMFORT_ACC_MAX * self.COMFORT_ACC_MIN
        if projected:
            c, s = math.cos(ego_vehicle.heading), math.sin(ego_vehicle.heading)
            other = front_vehicle.speed
            h = front_vehicle.heading
            dv = (speed * c - other * math.cos(h)) * c + (
                speed * s - other * math.sin(h)
            ) * s
        else:
            dv = speed - front_vehicle.speed
        return (
            self.DISTANCE_WANTED
            + speed * self.TIME_WANTED
            + speed * dv / (2 * math.sqrt(ab))
        )

    def handle_collisions(self, other, dt: float = 0) -> None:
        """highway-env's, without its exact test when its distance test rules a
        collision out (it then changes nothing)."""
        (x, y), (u, v) = xy(self.position), xy(other.position)
        dx, dy = u - x, v - y
        if (
            math.sqrt(dx * dx + dy * dy)
            > (self.diagonal + other.diagonal) / 2 + self.speed * dt
        ):
            return
        IDMVehicle.handle_collisions(self, other, dt)

    def _is_colliding(self, other, dt: float):
        """highway-env's, "apart" at once when its rectangle test is sure to
        say so (`clearly_apart`)."""
        if clearly_apart(self, other, dt):
            return False, False, None
        return IDMVehicle._is_colliding(self, other, dt)


class FastActorVehicle(FastIDMVehicle, ActorVehicle):
    """The project's `ActorVehicle` with the same methods on floats."""

    def step(self, dt: float) -> None:
        FastIDMVehicle.step(self, dt)
        if self.speed < 0.0:
            self.speed = 0.0

    def on_state_update(self) -> None:
        """`ActorVehicle.on_state_update`, searched compiled where the network
        can be (`FastNetwork.search`)."""
        network = self.road.network
        search = network.search
        if search is None:
            ActorVehicle.on_state_update(self)
            return
        self.lane_index = search.reachable(self.lane_index, self.position, self.heading)
        self.lane = network.get_lane(self.lane_index)

    act = ActorVehicle.act
    handle_collisions = ActorVehicle.handle_collisions


class FastRoad(Road):
    """highway-env's `Road` with its neighbour search compiled or on floats."""

    def neighbour_vehicles(self, vehicle, lane_index=None):
        """`Road.neighbour_vehicles`, compiled on the network's lane table
        (`repro.engine.fast.neighbours`) or on floats."""
        table = self.network.table
        if self.neighbour_vehicles_connected_lanes or table is None:
            return self.neighbour_vehicles_on_floats(vehicle, lane_index)
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        others = [
            v
            for v in self.vehicles + self.objects
            if v is not vehicle and not isinstance(v, Landmark)
        ]
        if not others:
            return None, None
        x, y = vehicle.position.tolist()
        positions = np.array([v.position for v in others], dtype=np.float64)
        front, rear = front_and_rear(table.rows, table.row[lane_index], x, y, positions)
        return (
            others[front] if front >= 0 else None,
            others[rear] if rear >= 0 else None,
        )

    def neighbour_vehicles_on_floats(self, vehicle, lane_index=None):
        """`Road.neighbour_vehicles` on floats."""
        if self.neighbour_vehicles_connected_lanes:
            return Road.neighbour_vehicles(self, vehicle, lane_index)
        lane_index = lane_index or vehicle.lane_index
        if not lane_index:
            return None, None
        lane = self.network.get_lane(lane_index)
        s = lane.local_coordinates(vehicle.position)[0]
        s_front = s_rear = None
        v_front = v_rear = None
        for v in self.vehicles + self.objects:
            if v is vehicle or isinstance(v, Landmark):
                continue
            s_v, lat_v = lane.local_coordinates(v.position)
            if not lane.on_lane(v.position, s_v, lat_v, margin=1):
                continue
            s_v += 0
            if s <= s_v and (s_front is None or s_v <= s_front):
                s_front = s_v
                v_front = v
            if s_v < s and (s_rear is None or s_v > s_rear):
                s_rear = s_v
                v_rear = v
        return v_front, v_rear


FAST_CLASSES = {
    IDMVehicle: FastIDMVehicle,
    ActorVehicle: FastActorVehicle,
    Road: FastRoad,
}
