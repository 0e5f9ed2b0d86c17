"""Roundabout (paper Fig. 4a, Table I): the EV on highway-env's south approach,
the IV circulating towards that entry. Actions: EV Accelerate / Decelerate; IV
Accelerate / Idle.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from highway_env.envs.roundabout_env import RoundaboutEnv
from highway_env.road.road import Road
from highway_env.vehicle.objects import Landmark

import qgame
from ego.behaviours import GiveWay, Hold, YieldTo
from ego.stream import stream_clear
from repro.scenarios.base import (
    LENGTH_M,
    SPAWNS,
    Initial,
    Scenario,
    Scene,
    add_background,
    add_stock_vehicle,
    approach_initial,
    has_traffic,
    place,
)
from repro.schema import Range, check_ranges, choice


@dataclass(frozen=True)
class RoundaboutConfig:
    """Initial-condition ranges and action behaviours of the roundabout scenario."""

    ev_distance_to_entry_m: Range = (25.0, 40.0)  # along the south approach
    ev_speed_mps: Range = (8.0, 11.0)
    iv_speed_mps: Range = (8.0, 11.0)
    conflict_offset_m: Range = (
        -8.0,
        -4.0,
    )  # IV arc length past the entry when the EV gets there
    ev_accelerate_delta_mps: float = 3.0  # EV "Accelerate": target v0 + delta
    iv_accelerate_delta_mps: float = 3.0  # IV "Accelerate": target v0 + delta
    iv_idle_speed_factor: float = 1.0  # IV "Idle": holds its initial speed times this
    ev_yield_gap_m: float = 6.0  # EV "Decelerate" enters once the IV is this far past
    success_ring_distance_m: float = 20.0  # success: EV this far along the ring
    spawn: str = "conflict"  # or "highway-env": roundabout-v0's vehicles (`SPAWNS`)

    def __post_init__(self) -> None:
        check_ranges(self, "roundabout")
        choice("roundabout.spawn", self.spawn, SPAWNS)


@dataclass(frozen=True)
class StockSpawn:
    """How highway-env's `RoundaboutEnv._make_vehicles` (roundabout-v0) places
    its vehicles: the ego (here the EV) on the south approach, the incoming
    vehicle (here the IV) in the outer ring lane, two more in the inner lane
    20 m either side of it and one on the east approach, each with a
    destination drawn from `destinations`; positions and speeds normal."""

    ev_lane: tuple = ("ser", "ses", 0)
    ev_longitudinal_m: float = 125.0
    ev_speed_mps: float = 8.0
    iv_lane: tuple = ("we", "sx", 1)
    iv_longitudinal_m: float = 5.0
    ring_lane: tuple = ("we", "sx", 0)
    ring_offsets_m: tuple = (20.0, -20.0)
    entering_lane: tuple = ("eer", "ees", 0)
    entering_longitudinal_m: float = 50.0
    speed_mps: float = 16.0
    position_deviation_m: float = 2.0
    speed_deviation_mps: float = 2.0
    destinations: tuple = ("exr", "sxr", "nxr")


STOCK = StockSpawn()


class Roundabout(Scenario):
    """EV entering the ring, IV on it; the path coordinate is the arc length past
    the EV's entry (negative on the approach)."""

    name = "roundabout"
    Config = RoundaboutConfig
    game = qgame.ROUNDABOUT
    view_bounds_m = ((-32.0, 32.0), (-12.0, 48.0))  # the entry and the ring
    conflict_half_m = LENGTH_M  # a car length either side of the entry
    conflict = "merging"  # the approach joins the IV's ring lane
    ENTRY = ("ses", "se", 0)  # the approach lane that ends at the ring
    CONFLICT = ("se", "ex", 1)  # the ring lane the EV enters; it starts at the conflict
    RING = (
        ("ne", "wx"),
        ("wx", "we"),
        ("we", "sx"),
        ("sx", "se"),
        ("se", "ex"),
        ("ex", "ee"),
        ("ee", "nx"),
        ("nx", "ne"),
    )

    @classmethod
    def make_network(cls):
        return RoundaboutEnv().road.network

    @functools.cached_property
    def _ring_start_m(self) -> dict[tuple[str, str], float]:
        """Arc length of each outer ring lane's start past the conflict point."""
        lengths = [self.network.get_lane((*edge, 1)).length for edge in self.RING]
        conflict = self.RING.index(self.CONFLICT[:2])
        starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        return {
            edge: float(starts[i] - starts[conflict])
            for i, edge in enumerate(self.RING)
        }

    def ring_progress_m(self, vehicle) -> float:
        """Signed arc length of `vehicle` past the conflict point (approach < 0)."""
        edge = vehicle.lane_index[:2]
        long = vehicle.lane.local_coordinates(vehicle.position)[0]
        if edge in self._ring_start_m:
            return self._ring_start_m[edge] + long
        if edge == self.ENTRY[:2]:
            return long - vehicle.lane.length
        if edge == ("ser", "ses"):
            return long - vehicle.lane.length - self.network.get_lane(self.ENTRY).length
        return np.inf  # on an exit: past the ring

    def sample_initial(self, rng, window_s):
        c = self.config
        if c.spawn == "highway-env":
            return self._stock_initial(rng)
        return approach_initial(
            rng, c.ev_distance_to_entry_m, c.ev_speed_mps, c.iv_speed_mps,
            c.conflict_offset_m, c.ev_accelerate_delta_mps,
            c.iv_accelerate_delta_mps, window_s,
        )  # fmt: skip

    def build(self, initial, road_rng, background=0):
        road = Road(network=self.network, np_random=road_rng)
        entry_len = self.network.get_lane(self.ENTRY).length
        d = initial.ev_start_m
        if d <= entry_len:
            ev_lane, ev_s = self.ENTRY, entry_len - d
        else:
            approach = ("ser", "ses", 0)
            ev_lane, ev_s = (
                approach,
                self.network.get_lane(approach).length - (d - entry_len),
            )
        ev = place(road, ev_lane, ev_s, initial.ev_v0_mps)
        ev.plan_route_to("nxs")
        iv_edge, iv_s = self._ring_position(-initial.iv_start_m)
        iv = place(road, (*iv_edge, 1), iv_s, initial.iv_v0_mps)
        if self.config.spawn == "highway-env":
            self._stock_traffic(road, iv)
        else:
            iv.plan_route_to("nxr")
        add_background(road, (*iv_edge, 0), iv_s, initial.iv_v0_mps, background)
        return Scene(self, road, ev, iv, initial, self.new_state())

    def _stock_initial(self, rng) -> Initial:
        """roundabout-v0's ego and incoming vehicle as the EV and the IV; no
        conflict is arranged (`conflict_offset_m` is NaN)."""
        spawn = STOCK
        approach = self.network.get_lane(spawn.ev_lane).length
        entry = self.network.get_lane(self.ENTRY).length
        iv_s = spawn.iv_longitudinal_m + rng.normal() * spawn.position_deviation_m
        iv_v0 = spawn.speed_mps + rng.normal() * spawn.speed_deviation_mps
        iv_progress = self._ring_start_m[spawn.iv_lane[:2]] + iv_s
        ev_distance = approach - spawn.ev_longitudinal_m + entry
        return Initial(ev_distance, spawn.ev_speed_mps, -iv_progress, iv_v0, math.nan)

    def _stock_traffic(self, road, iv) -> None:
        """roundabout-v0's destinations, behaviour draws and other vehicles,
        drawn from the road's generator."""
        spawn, rng = STOCK, road.np_random
        iv.plan_route_to(str(rng.choice(spawn.destinations)))
        iv.randomize_behavior()
        others = [(spawn.ring_lane, s) for s in spawn.ring_offsets_m]
        for lane, s in [*others, (spawn.entering_lane, spawn.entering_longitudinal_m)]:
            vehicle = add_stock_vehicle(
                road,
                lane,
                s + rng.normal() * spawn.position_deviation_m,
                spawn.speed_mps + rng.normal() * spawn.speed_deviation_mps,
            )
            vehicle.plan_route_to(str(rng.choice(spawn.destinations)))
            vehicle.randomize_behavior()

    def _ring_position(self, progress_m: float) -> tuple[tuple[str, str], float]:
        """The outer-ring lane and position `progress_m` past the conflict point."""
        starts = self._ring_start_m
        for edge in sorted(starts, key=starts.get, reverse=True):
            if starts[edge] <= progress_m:
                return edge, progress_m - starts[edge]
        raise ValueError(
            f"roundabout: IV start {-progress_m:.1f} m upstream is off the ring: "
            "narrow roundabout.iv_speed_mps or .ev_distance_to_entry_m"
        )

    def ev_behaviour(self, scene, action):
        c, iv = self.config, scene.iv
        speed = scene.initial.ev_v0_mps
        passed = c.ev_yield_gap_m + LENGTH_M
        traffic = has_traffic(scene)
        stream = functools.partial(stream_clear, scene, passed)
        if action == 0:  # Accelerate: blind speed-up into the ring
            go = Hold(speed + c.ev_accelerate_delta_mps)
            if not traffic:
                return go
            entry = self.network.get_lane(self.ENTRY)
            zone = Landmark(scene.road, entry.position(entry.length - LENGTH_M, 0.0))
            return GiveWay(go, zone, lambda: not stream(go.speed_mps))
        # Decelerate: stop before the ring until the IV has passed the entry
        # (and the rest of the stream lets the EV in)
        return YieldTo(
            leader=self._entry_line(scene),
            yield_speed_mps=speed,
            resume_speed_mps=speed,
            clear=lambda: (
                self.ring_progress_m(iv) >= passed and (not traffic or stream(speed))
            ),
        )

    def _entry_line(self, scene) -> Landmark:
        """A stop marker at the conflict point (IDM stops about 7.5 m before it)."""
        return Landmark(
            scene.road, self.network.get_lane(self.CONFLICT).position(0.0, 0.0)
        )

    def iv_behaviour(self, scene, action):
        c = self.config
        speed = scene.initial.iv_v0_mps
        if action == 0:  # Accelerate
            return Hold(speed + c.iv_accelerate_delta_mps)
        return Hold(speed * c.iv_idle_speed_factor)  # Idle: keep its speed

    def ev_cuts_in(self, scene):
        ev_progress = self.ring_progress_m(scene.ev)
        return ev_progress > -LENGTH_M and ev_progress > self.ring_progress_m(scene.iv)

    def update_success(self, scene):
        return self.ring_progress_m(scene.ev) >= self.config.success_ring_distance_m

    def finished(self, scene):
        return self.update_success(scene)

    # Geometry: arc length past the entry.

    def path_m(self, vehicle):
        return float(self.ring_progress_m(vehicle))

    def on_shared_path(self, vehicle):
        return self.path_m(vehicle) > -LENGTH_M

    def crosses_ev_path(self, vehicle):
        """On the ring, in (or steering into) the outer lane the EV enters."""
        edge, lane = vehicle.lane_index[:2], vehicle.lane_index[2]
        return edge in self._ring_start_m and (
            lane == self.CONFLICT[2] or vehicle.target_lane_index[2] == self.CONFLICT[2]
        )

    def committed(self, scene, deceleration_mps2):
        """It could not stop before the conflict point braking at the rate given."""
        return -self.path_m(scene.ev) < scene.ev.speed**2 / (2.0 * deceleration_mps2)

    @property
    def goal_m(self):
        return self.config.success_ring_distance_m

    def conflict_zone_m(self, ev_joined_m):
        """The cross-section of the ring lane at the entry."""
        return (-0.5 * LENGTH_M, 0.5 * LENGTH_M)
