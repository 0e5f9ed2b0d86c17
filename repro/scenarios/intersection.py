"""Unsignalised intersection (beyond the paper, which names intersections as
future work): on highway-env's four-way intersection road, the EV drives
straight through from the south and the IV from the west, on crossing paths.
Actions: EV Go / Yield; IV Go / Yield. The payoff table is the project's own
(`qgame.games.INTERSECTION`), not the paper's; the paper reports no rows for it.

Both players start on their approach holding their speed. Go: a blind
speed-up through the crossing. Yield: stop at the stop line until the other has
passed the conflict point by `yield_gap_m`, then go; if both yield, both wait
(the episode ends stuck, a failure). With traffic (a platoon behind the IV) the
EV also gives way to the platoon, going or yielding (`ego.stream`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from highway_env.envs.intersection_env import IntersectionEnv
from highway_env.road.lane import AbstractLane
from highway_env.road.road import Road
from highway_env.vehicle.objects import Landmark

import qgame
from ego.behaviours import GiveWay, Hold, YieldTo
from ego.stream import stream_clear
from repro.scenarios.base import (
    LENGTH_M,
    WIDTH_M,
    Scenario,
    Scene,
    add_background,
    approach_initial,
    has_traffic,
    place,
)
from repro.schema import Range, check_ranges

ROUTES = {  # (approach, crossing, exit) lanes: EV from the south, IV from the west
    "ev": (("o0", "ir0", 0), ("ir0", "il2", 0), ("il2", "o2", 0)),
    "iv": (("o1", "ir1", 0), ("ir1", "il3", 0), ("il3", "o3", 0)),
}
EDGES = {who: tuple(index[:2] for index in route) for who, route in ROUTES.items()}


@dataclass(frozen=True)
class IntersectionConfig:
    """Initial-condition ranges and action behaviours of the intersection scenario."""

    ev_distance_to_conflict_m: Range = (30.0, 45.0)  # along the EV's approach
    ev_speed_mps: Range = (8.0, 11.0)
    iv_speed_mps: Range = (8.0, 11.0)
    conflict_offset_m: Range = (-2.0, 2.0)  # IV lead at the conflict point, under s00
    ev_go_delta_mps: float = 2.0  # EV "Go": target speed v0 + delta
    iv_go_delta_mps: float = 2.0  # IV "Go": target speed v0 + delta
    yield_gap_m: float = 6.0  # a yielding player goes once the other is this far past
    success_past_conflict_m: float = 20.0  # success: EV this far past the conflict

    def __post_init__(self) -> None:
        check_ranges(self, "intersection")


class Intersection(Scenario):
    """EV and IV on crossing straight paths; each path coordinate is the distance
    past the point where the two paths cross (negative on the approach)."""

    name = "intersection"
    Config = IntersectionConfig
    game = qgame.games.INTERSECTION
    view_bounds_m = ((-30.0, 30.0), (-22.0, 32.0))  # the crossing and its approaches
    conflict_half_m = 0.5 * (LENGTH_M + AbstractLane.DEFAULT_WIDTH)  # box over a lane
    conflict = "crossing"

    @classmethod
    def make_network(cls):
        """`IntersectionEnv._make_road`'s network, without the env's reset: that
        reset also retunes highway-env's `IDMVehicle` class constants (jam
        distance, comfort accelerations), which would change every later episode
        of every scenario in the process."""
        env = IntersectionEnv.__new__(IntersectionEnv)
        env.config = IntersectionEnv.default_config()
        env.np_random = np.random.default_rng(0)  # stored by the road, never drawn
        env._make_road()
        return env.road.network

    @functools.cached_property
    def _route_lanes(self) -> dict[str, list]:
        return {
            who: [self.network.get_lane(index) for index in route]
            for who, route in ROUTES.items()
        }

    def _lanes(self, who: str):
        return self._route_lanes[who]

    @functools.cached_property
    def _conflict_s(self) -> dict[str, float]:
        """Where the two crossing lanes meet, along each player's crossing lane."""
        ev_cross, iv_cross = self._lanes("ev")[1], self._lanes("iv")[1]
        point = np.array([ev_cross.start[0], iv_cross.start[1]])
        return {
            who: float(self._lanes(who)[1].local_coordinates(point)[0])
            for who in ROUTES
        }

    def _path_of(self, who: str, vehicle) -> float:
        approach, cross, _ = self._lanes(who)
        s = float(vehicle.lane.local_coordinates(vehicle.position)[0])
        conflict = self._conflict_s[who]
        offsets = (-approach.length - conflict, -conflict, cross.length - conflict)
        return s + offsets[EDGES[who].index(vehicle.lane_index[:2])]

    def _position(self, who: str, path_m: float):
        """(lane index, longitudinal position) of path position `path_m` (approach)."""
        approach = self._lanes(who)[0]
        s = path_m + approach.length + self._conflict_s[who]
        if s < 0.0:
            raise ValueError(
                f"intersection: {who.upper()} start {-path_m:.1f} m before the "
                "conflict is off its approach: narrow the speed or distance ranges"
            )
        return ROUTES[who][0], s

    def sample_initial(self, rng, window_s):
        c = self.config
        return approach_initial(
            rng, c.ev_distance_to_conflict_m, c.ev_speed_mps, c.iv_speed_mps,
            c.conflict_offset_m, c.ev_go_delta_mps, c.iv_go_delta_mps, window_s,
        )  # fmt: skip

    def build(self, initial, road_rng, background=0):
        road = Road(network=self.network, np_random=road_rng)
        ev = place(road, *self._position("ev", -initial.ev_start_m), initial.ev_v0_mps)
        ev.plan_route_to(ROUTES["ev"][-1][1])
        iv = place(road, *self._position("iv", -initial.iv_start_m), initial.iv_v0_mps)
        iv.plan_route_to(ROUTES["iv"][-1][1])
        lane, s = self._position("iv", -initial.iv_start_m)
        for i in range(background):  # a platoon behind the IV, 30 m apart
            add_background(road, lane, s - 30.0 * (i + 1), initial.iv_v0_mps, 1)
            road.vehicles[-1].plan_route_to(ROUTES["iv"][-1][1])
        return Scene(self, road, ev, iv, initial, self.new_state())

    def _stop_line(self, scene, who: str) -> Landmark:
        approach = self._lanes(who)[0]
        return Landmark(scene.road, approach.position(approach.length, 0.0))

    def _zone_entry(self, scene) -> Landmark:
        """Where the EV's box would start to overlap the IV's lane."""
        approach = self._lanes("ev")[0]
        s = approach.length + self._conflict_s["ev"] - self.conflict_half_m
        return Landmark(scene.road, approach.position(s, 0.0))

    def _yield(self, scene, who: str, other, stream=lambda: True) -> YieldTo:
        """Stop at the stop line until `other` is `yield_gap_m` past the conflict
        (and, for the EV, until the stream lets it through: `ego.stream`)."""
        speed = getattr(scene.initial, f"{who}_v0_mps")
        gap = self._passed_m
        return YieldTo(
            leader=self._stop_line(scene, who),
            yield_speed_mps=speed,
            resume_speed_mps=speed,
            clear=lambda: self.path_m(other) >= gap and stream(),
        )

    @property
    def _passed_m(self) -> float:
        return self.config.yield_gap_m + LENGTH_M

    def ev_behaviour(self, scene, action):
        go = action == 0
        speed = scene.initial.ev_v0_mps + (self.config.ev_go_delta_mps if go else 0.0)
        if not has_traffic(scene):  # the paper protocol's two vehicles
            return Hold(speed) if go else self._yield(scene, "ev", scene.iv)
        stream = functools.partial(stream_clear, scene, self._passed_m, speed)
        if go:  # blind to the IV, giving way to the rest of the stream
            return GiveWay(Hold(speed), self._zone_entry(scene), lambda: not stream())
        return self._yield(scene, "ev", scene.iv, stream)

    def iv_behaviour(self, scene, action):
        if action == 0:  # Go
            return Hold(scene.initial.iv_v0_mps + self.config.iv_go_delta_mps)
        return self._yield(scene, "iv", scene.ev)

    def ev_cuts_in(self, scene):
        ev, iv = self.path_m(scene.ev), self.path_m(scene.iv)
        return ev > -LENGTH_M and ev > iv

    def update_success(self, scene):
        return self.path_m(scene.ev) >= self.config.success_past_conflict_m

    def finished(self, scene):
        return self.update_success(scene)

    # Geometry: distance past the crossing point, each along its own path.

    def path_m(self, vehicle):
        """Along the route whose lanes `vehicle` is on (inf: off both routes)."""
        edge = vehicle.lane_index[:2]
        for who in ("ev", "iv"):
            if edge in EDGES[who]:
                return self._path_of(who, vehicle)
        return np.inf

    def on_shared_path(self, vehicle):
        """In the crossing: its box overlaps the other player's lane."""
        return abs(self.path_m(vehicle)) < self.conflict_half_m

    def crosses_ev_path(self, vehicle):
        """On the IV's route: its approach, the crossing or its exit."""
        return vehicle.lane_index[:2] in EDGES["iv"]

    def committed(self, scene, deceleration_mps2):
        """It could not stop before the conflict point braking at the rate given."""
        return -self.path_m(scene.ev) < scene.ev.speed**2 / (2.0 * deceleration_mps2)

    @property
    def goal_m(self):
        return self.config.success_past_conflict_m

    def conflict_zone_m(self, ev_joined_m):
        """Where the bodies would overlap, the paths crossing at right angles: a
        centre within half a length and half the other's width of the crossing."""
        half = 0.5 * (LENGTH_M + WIDTH_M)
        return (-half, half)
