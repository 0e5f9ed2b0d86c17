"""What every scenario is: the `Scenario` interface, an episode's `Scene`, and
the typed `Initial` conditions, with the helpers the scenario modules share.

A scenario knows everything about itself (its config section, payoff game,
road, initial conditions, behaviours, success rule, the geometry the baselines
ask about, what a recording draws and which paper rows it has); the rest of the
code asks the scenario and never which scenario it is. Episodes step a fresh
highway-env `Road` on the scenario's network directly, without observations or
rewards. Every choice is stated in `docs/protocol.md`.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle

import qgame
from ego.behaviours import Hold, ReactTo
from ego.scene import Initial, Scene
from repro import paper
from repro.engine.actors import ActorVehicle
from repro.engine.lanes import memoise_coordinates
from repro.paper import PaperRow
from repro.schema import Range

SPAWNS = ("conflict", "highway-env")
"""A scenario section's `spawn`: `conflict` draws the EV and the IV from its
ranges so that they meet under s00; `highway-env` places the EV, the IV and
the traffic as highway-env's own environment of the scenario does."""
TAU_SPEED_S = 1.0 / ControlledVehicle.KP_A  # time constant of highway-env's speed loop
LENGTH_M = ControlledVehicle.LENGTH
WIDTH_M = ControlledVehicle.WIDTH
CONFLICTS = ("merging", "crossing")
"""How the two paths meet (the encounter types of SUMO's SSM device): `merging`,
they run on as one lane past the conflict area; `crossing`, they part again."""
Zone = tuple[float, float]
ViewBounds = tuple[tuple[float, float], tuple[float, float]]


class Scenario(ABC):
    """A use case on a highway-env road: two players with two actions each."""

    name: ClassVar[str]
    Config: ClassVar[type]  # the frozen dataclass of its run-config section
    game: ClassVar[qgame.Game]
    view_bounds_m: ClassVar[ViewBounds]  # the recording's road view, (x, y) ranges
    conflict_half_m: ClassVar[float]  # a stream vehicle within this of the conflict
    # point (path coordinate) is in the EV's way (`ego.stream`)

    def __init__(self, config):
        self.config = config

    @classmethod
    def paper_rows(cls) -> dict[str, PaperRow]:
        """The paper's results-table rows of this scenario, by method (none: {})."""
        return {m: row for (s, m), row in paper.RESULTS.items() if s == cls.name}

    # The road ---------------------------------------------------------------

    @classmethod
    @abstractmethod
    def make_network(cls) -> RoadNetwork:
        """highway-env's road network of the scenario."""

    @property
    def network(self) -> RoadNetwork:
        """The network, built once per process."""
        return _network(type(self))

    def obstacle_positions(self) -> list[np.ndarray]:
        """Where fixed obstacles stand (the recording draws them)."""
        return []

    # An episode -------------------------------------------------------------

    @abstractmethod
    def sample_initial(self, rng: np.random.Generator, window_s: float) -> Initial:
        """Draw one episode's initial conditions from the configured ranges."""

    @abstractmethod
    def build(
        self, initial: Initial, road_rng: np.random.RandomState, background: int = 0
    ) -> Scene:
        """Place both vehicles (and `background` IDM vehicles) on a fresh road."""

    def new_state(self) -> object:
        """The scenario's own per-episode state (None: it needs none)."""
        return None

    @abstractmethod
    def ev_behaviour(self, scene: Scene, action: int):
        """The EV's behaviour for its action (0: the table's first action)."""

    @abstractmethod
    def iv_behaviour(self, scene: Scene, action: int):
        """The IV's behaviour for its action (0: the table's first action)."""

    @abstractmethod
    def ev_cuts_in(self, scene: Scene) -> bool:
        """True while the EV enters the IV's path ahead of it (a reactive IV brakes)."""

    def iv_reactive_behaviour(self, scene: Scene) -> ReactTo:
        """The `reactive` IV: IDM at its initial speed, braking for a cut-in EV."""
        return ReactTo(
            scene.ev, scene.initial.iv_v0_mps, lambda: self.ev_cuts_in(scene)
        )

    @abstractmethod
    def update_success(self, scene: Scene) -> bool:
        """Update progress; True once the EV has met the success condition."""

    @abstractmethod
    def finished(self, scene: Scene) -> bool:
        """True once the episode can end (success reached or no longer reachable)."""

    # Geometry the baselines use ----------------------------------------------

    @abstractmethod
    def path_m(self, vehicle) -> float:
        """Position along the vehicle's path [m], growing in the direction of
        travel, in a coordinate both players share: the difference of the two is
        the IV's lead at the conflict point (inf past the scenario's area)."""

    @abstractmethod
    def on_shared_path(self, vehicle) -> bool:
        """Whether `vehicle` is on (or changing into) the other player's path."""

    @abstractmethod
    def crosses_ev_path(self, vehicle) -> bool:
        """Whether `vehicle` drives where the EV must cross or join: the stream
        the IV belongs to (`ego.stream`)."""

    def conflict_m(self, scene: Scene) -> float:
        """The path coordinate of the point where the EV meets the stream."""
        return 0.0

    @abstractmethod
    def committed(self, scene: Scene, deceleration_mps2: float) -> bool:
        """Whether the EV can no longer take back its manoeuvre."""

    @property
    @abstractmethod
    def goal_m(self) -> float:
        """Path position at which the EV's manoeuvre is complete [m]."""

    def lane_offset_m(self, vehicle) -> float:
        """Lateral distance from the EV's a-priori lane [m] (0: its route is it)."""
        return 0.0

    # Where the paths meet (the surrogate safety measures, repro.engine.measures)

    conflict: ClassVar[str]  # one of CONFLICTS

    @abstractmethod
    def conflict_zone_m(self, ev_joined_m: float) -> Zone | None:
        """The conflict area as the `path_m` positions of a vehicle's centre while
        its body covers it, given where the EV's centre first lay in the IV's
        lane (NaN: not yet); None while the EV's path leads into none."""


@functools.cache
def _network(cls: type[Scenario]) -> RoadNetwork:
    return memoise_coordinates(cls.make_network())


def travel_m(v0_mps: float, target_mps: float, t_s: float) -> float:
    """Distance covered in `t_s` by highway-env's first-order speed tracking.

    With dv/dt = (v_target - v) / tau: x(t) = v_t t - (v_t - v0) tau (1 - exp(-t/tau)).
    """
    if t_s <= 0.0:
        return 0.0
    return target_mps * t_s - (target_mps - v0_mps) * TAU_SPEED_S * (
        1.0 - np.exp(-t_s / TAU_SPEED_S)
    )


def approach_initial(
    rng: np.random.Generator,
    distance_m: Range,
    ev_speed_mps: Range,
    iv_speed_mps: Range,
    offset_m: Range,
    ev_delta_mps: float,
    iv_delta_mps: float,
    window_s: float,
) -> Initial:
    """Initial conditions of an EV that approaches the conflict point while the IV
    heads for it on its own path (roundabout, intersection).

    The EV starts `distance_m` before the conflict point, holds v0 for the window,
    then tracks v0 + `ev_delta_mps` (its first action) and arrives at t_c; the IV
    starts where, tracking v0 + `iv_delta_mps` (its first action) from t = 0, it is
    `offset_m` past the conflict point at t_c. Draw order: distance, EV speed, IV
    speed, offset.
    """
    ev_d0 = rng.uniform(*distance_m)
    ev_v0 = rng.uniform(*ev_speed_mps)
    iv_v0 = rng.uniform(*iv_speed_mps)
    offset = rng.uniform(*offset_m)
    t_c = arrival_s(ev_d0, ev_v0, ev_v0 + ev_delta_mps, window_s)
    iv_back = travel_m(iv_v0, iv_v0 + iv_delta_mps, t_c) - offset
    return Initial(ev_d0, ev_v0, iv_back, iv_v0, offset)


def arrival_s(
    distance_m: float, v0_mps: float, target_mps: float, hold_s: float
) -> float:
    """Time to cover `distance_m`: speed v0 for `hold_s`, then tracking `target_mps`."""
    if distance_m <= v0_mps * hold_s:
        return distance_m / v0_mps
    low, high = 0.0, 600.0
    remaining = distance_m - v0_mps * hold_s
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (
            (mid, high) if travel_m(v0_mps, target_mps, mid) < remaining else (low, mid)
        )
    return hold_s + 0.5 * (low + high)


def place(
    road: Road, lane_index, longitudinal_m: float, speed_mps: float
) -> ActorVehicle:
    """An actor at `longitudinal_m` on the lane, holding its speed (the approach)."""
    lane = road.network.get_lane(lane_index)
    vehicle = ActorVehicle(
        road,
        lane.position(longitudinal_m, 0.0),
        heading=lane.heading_at(longitudinal_m),
        speed=speed_mps,
        behaviour=Hold(speed_mps),
    )
    road.vehicles.append(vehicle)
    return vehicle


def has_traffic(scene: Scene) -> bool:
    """Whether the road holds vehicles besides the EV and the IV."""
    return len(scene.road.vehicles) > 2


def add_background(
    road: Road, lane_index, around_m: float, speed_mps: float, count: int
):
    """`count` IDM vehicles on `lane_index`, 30 m apart around `around_m`."""
    lane = road.network.get_lane(lane_index)
    for i in range(count):
        s = around_m + 30.0 * (i - count // 2)
        vehicle = IDMVehicle(
            road,
            lane.position(s, 0.0),
            lane.heading_at(s),
            speed_mps,
            enable_lane_change=False,
        )
        road.vehicles.append(vehicle)


def add_stock_vehicle(
    road: Road, lane_index, longitudinal_m: float, speed_mps: float
) -> IDMVehicle:
    """A vehicle as highway-env's stock environments spawn theirs: an
    `IDMVehicle` (lane changes on) made on the lane by `make_on_lane`."""
    vehicle = IDMVehicle.make_on_lane(road, lane_index, longitudinal_m, speed_mps)
    road.vehicles.append(vehicle)
    return vehicle
