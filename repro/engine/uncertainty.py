"""Protocols under uncertainty: what the EV perceives, when the IV acts, how fast
the EV's choice takes effect.

The config section `[uncertainty]` holds every knob; each default is "off" and
reproduces the paper protocol exactly (no random draw is made for a knob that
is off). The episode asks three small objects, once per step:

- `IvSchedule`: the IV starts its action after an onset delay and may switch
  it at a Poisson rate, each new action drawn from its IV policy;
- `Perception`: the scene as the EV perceives it (every other vehicle's
  position and speed with Gaussian noise, optionally seen `latency_s` late, and
  the estimate of the IV's acceleration, `repro.engine.estimate`, with its own
  Gaussian error, and its reading, which the misreading model flips with one
  rate per reading); every policy decides on it, the episodes table keeps the
  ground truth;
- `Actuator`: a new EV behaviour takes effect `ev_actuation_delay_s` later.

Motivation and preset values: docs/protocol.md, "Protocols under uncertainty".
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ego.behaviours import Hold
from ego.twin import twin
from repro.engine.estimate import Estimate, SpeedTrack
from repro.engine.iv_policies import REACTIVE_ACTION, IvPolicy
from repro.scenarios import Initial, Scene
from repro.schema import ConfigError, Range, check_ranges

PERCEPTION = {"perception": True}
"""The metadata that declares a knob a perception knob: what the EV perceives
is exact exactly when every such knob is off (`Uncertainty.perceives_exactly`)."""
MISREADINGS = ("misread_going_rate", "misread_yielding_rate")
"""The misreading model's rates: the chance that the EV reads the IV's
behaviour as the other one, per reading (docs/protocol.md, "paper-calibrated")."""


@dataclass(frozen=True)
class Uncertainty:
    """The uncertainty knobs (all off by default: the paper protocol)."""

    iv_switch_rate_hz: float = 0.0  # IV re-draws its action at this Poisson rate
    iv_onset_delay_s: Range = (0.0, 0.0)  # IV holds its speed this long, drawn
    position_noise_m: float = field(default=0.0, metadata=PERCEPTION)  # std of the
    # perceived position of the IV and of every other vehicle, per axis
    speed_noise_mps: float = field(default=0.0, metadata=PERCEPTION)  # std of the
    # perceived speed of the IV and of every other vehicle
    acceleration_noise_mps2: float = field(default=0.0, metadata=PERCEPTION)  # std
    # of the perceived IV window acceleration
    perception_latency_s: float = field(default=0.0, metadata=PERCEPTION)  # the EV
    # perceives the IV and every other vehicle this late
    misread_going_rate: float = field(default=0.0, metadata=PERCEPTION)  # chance
    # that an IV read as accelerating (going) is read as not (yielding)
    misread_yielding_rate: float = field(default=0.0, metadata=PERCEPTION)  # chance
    # that an IV read as not accelerating (yielding) is read as accelerating
    ev_actuation_delay_s: float = 0.0  # a new EV behaviour takes effect this late
    initial_position_jitter_m: float = 0.0  # std added to both start positions
    initial_speed_jitter_mps: float = 0.0  # std added to both initial speeds
    traffic_randomize_behavior: bool = False  # background IDM draws its parameters

    def __post_init__(self) -> None:
        check_ranges(self, "uncertainty")
        for name, value in vars(self).items():
            low = value[0] if isinstance(value, tuple) else value
            if low < 0:
                raise ConfigError(f"uncertainty.{name}: must be >= 0, got {value}")
        for name in MISREADINGS:
            if not getattr(self, name) <= 1:
                raise ConfigError(
                    f"uncertainty.{name}: must be in [0, 1], got {getattr(self, name)}"
                )

    @property
    def perceives_exactly(self) -> bool:
        """Every perception knob (declared with `PERCEPTION`) is off."""
        return not any(getattr(self, name) for name in perception_knobs())


def perception_knobs() -> tuple[str, ...]:
    """The knobs declared as perception knobs, in declaration order."""
    return tuple(f.name for f in fields(Uncertainty) if f.metadata.get("perception"))


def jitter_initial(initial: Initial, u: Uncertainty, rng: np.random.Generator):
    """Initial conditions with Gaussian jitter on positions and speeds, as
    highway-env's stock environments spread their vehicles (speeds kept >= 0)."""
    if not (u.initial_position_jitter_m or u.initial_speed_jitter_mps):
        return initial
    dx = rng.normal(0.0, u.initial_position_jitter_m, 2)
    dv = rng.normal(0.0, u.initial_speed_jitter_mps, 2)
    return replace(
        initial,
        ev_start_m=initial.ev_start_m + dx[0],
        iv_start_m=initial.iv_start_m + dx[1],
        ev_v0_mps=max(0.0, initial.ev_v0_mps + dv[0]),
        iv_v0_mps=max(0.0, initial.iv_v0_mps + dv[1]),
    )


def randomize_traffic(scene: Scene, u: Uncertainty) -> None:
    """highway-env's own behaviour randomisation for every background vehicle."""
    if u.traffic_randomize_behavior:
        for vehicle in scene.road.vehicles:
            if vehicle is not scene.ev and vehicle is not scene.iv:
                vehicle.randomize_behavior()


class IvSchedule:
    """When the IV starts its action, and when it changes its mind."""

    def __init__(self, scene, policy: IvPolicy, first: int, u: Uncertainty, rng, dt):
        self.scene, self.policy, self.action = scene, policy, first
        self.rng, self.dt, self.rate = rng, dt, u.iv_switch_rate_hz
        low, high = u.iv_onset_delay_s
        self.onset_s = rng.uniform(low, high) if high > 0 else 0.0
        self.switches: list[tuple[float, int]] = []  # (t, new action), for the log
        self.started = self.onset_s == 0
        if self.started:
            self._act()
        else:
            scene.iv.behaviour = Hold(scene.initial.iv_v0_mps)

    def _act(self) -> None:
        world, scene = self.scene.scenario, self.scene
        scene.iv.behaviour = (
            world.iv_reactive_behaviour(scene)
            if self.action == REACTIVE_ACTION
            else world.iv_behaviour(scene, self.action)
        )

    def step(self, t: float) -> None:
        """Start the action at its onset; switch at rate `iv_switch_rate_hz`."""
        if not self.started and t >= self.onset_s - 1e-9:
            self.started = True
            self._act()
        if not (self.started and self.rate) or self.action == REACTIVE_ACTION:
            return
        if self.rng.random() < 1.0 - math.exp(-self.rate * self.dt):
            new = self.policy.draw(self.scene.scenario.game, self.rng)
            if new != self.action:
                self.action = new
                self.switches.append((t, new))
                self._act()


class Perception:
    """The scene as the EV perceives it (the scene itself when perception is exact).

    Every vehicle but the EV goes through the same channel: the IV first, then
    the traffic in road order, each with the same latency and noise.
    """

    def __init__(
        self, u: Uncertainty, rng: np.random.Generator, dt: float, estimate: Estimate
    ):
        self.u, self.rng, self.estimate = u, rng, estimate
        self.misread_rng = rng.spawn(1)[0]  # its own stream: the noise draws of an
        # episode are the same whether the misreading model is on or off
        self.delay_steps = round(u.perception_latency_s / dt)
        self.history: collections.deque = collections.deque(maxlen=self.delay_steps + 1)
        self.track = SpeedTrack(estimate, dt, self.delay_steps)

    def record(self, scene: Scene) -> None:
        """Remember every perceived vehicle's state this step (for the latency),
        and the IV's speed (for the estimate)."""
        self.track.record(float(scene.iv.speed))
        if self.delay_steps:
            self.history.append(
                [
                    (v.position.copy(), float(v.speed), float(v.heading), v.lane_index)
                    for v in perceived(scene)
                ]
            )

    def observe(self, scene: Scene) -> Scene:
        """The perceived scene, with `extras` filled for the policies."""
        window_acceleration_mps2 = self.track.acceleration_mps2()
        if self.u.perceives_exactly:
            self._estimate(scene, window_acceleration_mps2)
            return scene
        seen = twin(scene)
        vehicles = perceived(seen)
        if self.delay_steps and self.history:
            for vehicle, state in zip(vehicles, self.history[0], strict=True):
                position, speed, heading, lane_index = state
                vehicle.position, vehicle.speed = position.copy(), speed
                vehicle.heading, vehicle.lane_index = heading, lane_index
                vehicle.lane = seen.road.network.get_lane(lane_index)
        iv, *traffic = vehicles
        self._blur(iv)
        noise = self.rng.normal(0.0, self.u.acceleration_noise_mps2)
        self._estimate(seen, window_acceleration_mps2 + noise)
        for vehicle in traffic:
            self._blur(vehicle)
        return seen

    def _estimate(self, seen: Scene, acceleration_mps2: float) -> None:
        """The IV's acceleration estimate and its reading, for every policy."""
        seen.extras["iv_window_acceleration_mps2"] = acceleration_mps2
        reading = self.estimate.accelerating(acceleration_mps2)
        seen.extras["iv_accelerating"] = self._misread(reading)

    def _misread(self, accelerating: bool) -> bool:
        """The reading after the misreading model: flipped with the rate of its
        kind, one uniform draw per decision (none while both rates are 0)."""
        going, yielding = self.u.misread_going_rate, self.u.misread_yielding_rate
        if not (going or yielding):
            return accelerating
        rate = going if accelerating else yielding
        return accelerating != (self.misread_rng.random() < rate)

    def _blur(self, vehicle) -> None:
        """Gaussian noise on the vehicle's position (per axis) and speed."""
        vehicle.position = vehicle.position + self.rng.normal(
            0.0, self.u.position_noise_m, 2
        )
        speed = vehicle.speed + self.rng.normal(0.0, self.u.speed_noise_mps)
        vehicle.speed = max(0.0, speed)


def perceived(scene: Scene) -> list:
    """The vehicles the EV perceives: the IV, then the traffic in road order."""
    return [scene.iv] + [
        v for v in scene.road.vehicles if v is not scene.ev and v is not scene.iv
    ]


class Actuator:
    """Applies the EV's new behaviour `ev_actuation_delay_s` after it is chosen."""

    def __init__(self, u: Uncertainty):
        self.delay_s = u.ev_actuation_delay_s
        self.pending: collections.deque = collections.deque()

    def request(self, t: float, behaviour) -> None:
        self.pending.append((t + self.delay_s, behaviour))

    def step(self, scene: Scene, t: float) -> None:
        while self.pending and self.pending[0][0] <= t + 1e-9:
            scene.ev.behaviour = self.pending.popleft()[1]
