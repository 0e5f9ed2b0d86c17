"""Merging (paper Fig. 4b, Table II): the EV on highway-env's merge ramp, the IV
in the right main lane. Actions: EV Merge / Not Merge; IV Accelerate / Decelerate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from highway_env.envs.merge_env import MergeEnv
from highway_env.road.road import Road
from highway_env.vehicle.objects import Obstacle

import qgame
from ego.behaviours import Hold, YieldTo
from ego.stream import stream_clear
from repro.scenarios.base import (
    LENGTH_M,
    SPAWNS,
    Initial,
    Scenario,
    Scene,
    add_background,
    add_stock_vehicle,
    has_traffic,
    place,
    travel_m,
)
from repro.schema import ConfigError, Range, check_ranges, choice


@dataclass(frozen=True)
class MergingConfig:
    """Initial-condition ranges and action behaviours of the merging scenario."""

    ev_start_x_m: Range = (150.0, 170.0)  # EV on the ramp, x of its centre
    ev_speed_mps: Range = (14.0, 17.0)
    iv_speed_mps: Range = (15.0, 18.0)
    conflict_x_m: float = 240.0  # where a merging EV meets the right main lane
    conflict_offset_m: Range = (-1.5, 1.5)  # IV lead over the EV there, under s00
    iv_accelerate_delta_mps: float = 4.0  # IV "Accelerate": target speed v0 + delta
    iv_decelerate_speed_mps: float = 8.0  # IV "Decelerate": yields, slowing to this
    ev_yield_speed_mps: float = 8.0  # EV "Not Merge": yields, slowing to this
    merge_gap_m: float = 8.0  # EV "Not Merge" changes lane once the IV leads by this
    success_past_x_m: float = 330.0  # episode ends once the EV passes this x
    spawn: str = "conflict"  # or "highway-env": merge-v0's vehicles (`SPAWNS`)

    def __post_init__(self) -> None:
        check_ranges(self, "merging")
        choice("merging.spawn", self.spawn, SPAWNS)
        if not (self.ev_start_x_m[0] >= 0.0 and self.ev_start_x_m[1] <= 220.0):
            raise ConfigError("merging.ev_start_x_m: must lie within [0, 220] m")


@dataclass(frozen=True)
class StockSpawn:
    """How highway-env's `MergeEnv._make_vehicles` (merge-v0) places its
    vehicles: its merging vehicle on the ramp (here the EV), its ego in the
    right main lane (here the IV), and `others` (x, speed) in a main lane
    drawn uniformly, x and speed spread uniformly by the half-widths given."""

    ev_x_m: float = 110.0
    ev_speed_mps: float = 20.0
    iv_x_m: float = 30.0
    iv_speed_mps: float = 30.0
    others: tuple = ((90.0, 29.0), (70.0, 31.0), (5.0, 31.5))
    position_spread_m: float = 5.0
    speed_spread_mps: float = 1.0


STOCK = StockSpawn()


@dataclass
class MergeProgress:
    """The merging episode's own state."""

    merged: bool = False  # the EV reached the main lane before the ramp's end


class Merging(Scenario):
    """EV on the ramp, IV in the right main lane; the path coordinate is x."""

    name = "merging"
    Config = MergingConfig
    game = qgame.MERGING
    view_bounds_m = ((150.0, 315.0), (-6.0, 18.0))  # the ramp, the merge, the obstacle
    conflict_half_m = LENGTH_M  # a car length either side of the EV
    conflict = "merging"  # the EV's lane change joins the IV's lane
    RAMP = ("b", "c", 2)
    MAIN = ("b", "c", 1)

    @classmethod
    def make_network(cls):
        return MergeEnv().road.network

    @property
    def merge_start_x_m(self) -> float:
        return float(self.network.get_lane(self.RAMP).start[0])

    @property
    def ramp_end_x_m(self) -> float:
        return float(self.network.get_lane(self.RAMP).end[0])

    def obstacle_positions(self):
        return [self.network.get_lane(self.RAMP).end]

    def sample_initial(self, rng, window_s):
        c = self.config
        if c.spawn == "highway-env":  # merge-v0 draws nothing for these two
            return Initial(
                STOCK.ev_x_m, STOCK.ev_speed_mps, STOCK.iv_x_m, STOCK.iv_speed_mps,
                math.nan,
            )  # fmt: skip
        ev_x0 = rng.uniform(*c.ev_start_x_m)
        ev_v0 = rng.uniform(*c.ev_speed_mps)
        iv_v0 = rng.uniform(*c.iv_speed_mps)
        offset = rng.uniform(*c.conflict_offset_m)
        # Under Merge the EV holds its speed; it reaches the conflict point at t_c.
        t_c = (c.conflict_x_m - ev_x0) / ev_v0
        iv_x0 = (
            c.conflict_x_m
            + offset
            - travel_m(iv_v0, iv_v0 + c.iv_accelerate_delta_mps, t_c)
        )
        return Initial(ev_x0, ev_v0, iv_x0, iv_v0, offset)

    def build(self, initial, road_rng, background=0):
        road = Road(network=self.network, np_random=road_rng)
        road.objects.append(Obstacle(road, self.network.get_lane(self.RAMP).end))
        ev_lane, ev_s = (
            (("j", "k", 0), initial.ev_start_m)
            if initial.ev_start_m < 150.0
            else (("k", "b", 0), initial.ev_start_m - 150.0)
        )
        ev = place(road, ev_lane, ev_s, initial.ev_v0_mps)
        iv = place(road, ("a", "b", 1), initial.iv_start_m, initial.iv_v0_mps)
        add_background(
            road, ("a", "b", 0), initial.iv_start_m, initial.iv_v0_mps, background
        )
        if self.config.spawn == "highway-env":
            self._stock_traffic(road)
        return Scene(self, road, ev, iv, initial, self.new_state())

    def _stock_traffic(self, road) -> None:
        """merge-v0's other vehicles, drawn in its order from the road's generator."""
        rng = road.np_random
        for x_m, speed_mps in STOCK.others:
            lane = ("a", "b", int(rng.randint(2)))
            x = x_m + rng.uniform(-STOCK.position_spread_m, STOCK.position_spread_m)
            v = speed_mps + rng.uniform(-STOCK.speed_spread_mps, STOCK.speed_spread_mps)
            add_stock_vehicle(road, lane, x, v)

    def new_state(self) -> MergeProgress:
        return MergeProgress()

    @staticmethod
    def on_main(vehicle) -> bool:
        """Whether `vehicle` is in one of the two main lanes (not on the ramp)."""
        return vehicle.lane_index[0] in ("a", "b", "c") and vehicle.lane_index[2] in (
            0,
            1,
        )

    def _to_main(self, vehicle):
        return self.MAIN if vehicle.lane_index == self.RAMP else None

    def ev_behaviour(self, scene, action):
        c, ev, iv = self.config, scene.ev, scene.iv
        speed = scene.initial.ev_v0_mps
        passed = c.merge_gap_m + LENGTH_M
        traffic = has_traffic(scene)
        if action == 0:  # Merge: hold speed, change lane as soon as the ramp allows
            if not traffic:
                return Hold(speed, lane=self._to_main)
            # ... and the rest of the stream leaves it room
            return Hold(
                speed,
                lane=lambda v: (
                    self._to_main(v) if stream_clear(scene, passed, speed) else None
                ),
            )
        # Not Merge: drop behind the IV, change lane once it leads by merge_gap_m
        # (and the rest of the stream leaves room)
        return YieldTo(
            leader=iv,
            yield_speed_mps=c.ev_yield_speed_mps,
            resume_speed_mps=speed,
            clear=lambda: (
                iv.position[0] - ev.position[0] >= passed
                and (not traffic or stream_clear(scene, passed, speed))
            ),
            lane_when_clear=self._to_main,
        )

    def iv_behaviour(self, scene, action):
        c, ev, iv = self.config, scene.ev, scene.iv
        speed = scene.initial.iv_v0_mps
        if action == 0:  # Accelerate: blind speed-up by iv_accelerate_delta_mps
            return Hold(speed + c.iv_accelerate_delta_mps)
        # Decelerate: slow down and keep behind the EV until it has merged ahead
        return YieldTo(
            leader=ev,
            yield_speed_mps=c.iv_decelerate_speed_mps,
            resume_speed_mps=speed,
            clear=lambda: self.on_main(ev) and ev.position[0] > iv.position[0],
        )

    def ev_cuts_in(self, scene):
        ev, iv = scene.ev, scene.iv
        heading_in = self.on_main(ev) or ev.target_lane_index == self.MAIN
        return heading_in and ev.position[0] > iv.position[0]

    def update_success(self, scene):
        ev = scene.ev
        if self.on_main(ev) and ev.position[0] <= self.ramp_end_x_m:
            scene.state.merged = True
        return scene.state.merged and ev.position[0] > self.config.success_past_x_m

    def finished(self, scene):
        return scene.ev.position[0] > self.config.success_past_x_m

    # Geometry: the two paths run side by side along x.

    def path_m(self, vehicle):
        return float(vehicle.position[0])

    def on_shared_path(self, vehicle):
        return self.on_main(vehicle) or vehicle.target_lane_index == self.MAIN

    def crosses_ev_path(self, vehicle):
        """In (or changing into) the right main lane, the lane the EV joins."""
        lane = self.MAIN[2]
        return self.on_main(vehicle) and (
            vehicle.lane_index[2] == lane or vehicle.target_lane_index[2] == lane
        )

    def conflict_m(self, scene):
        """The EV joins the main lane where it is."""
        return self.path_m(scene.ev)

    def committed(self, scene, deceleration_mps2):
        """Its lane change has begun."""
        return self.on_shared_path(scene.ev)

    @property
    def goal_m(self):
        return self.config.success_past_x_m

    def lane_offset_m(self, vehicle):
        lane = self.network.get_lane(self.MAIN)
        return abs(float(lane.local_coordinates(vehicle.position)[1]))

    def conflict_zone_m(self, ev_joined_m):
        """The cross-section of the main lane where the EV's centre entered it
        (none before: on the ramp its path runs beside the IV's)."""
        if math.isnan(ev_joined_m):
            return None
        return (ev_joined_m - 0.5 * LENGTH_M, ev_joined_m + 0.5 * LENGTH_M)
