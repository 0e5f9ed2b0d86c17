"""What an episode measures beyond its outcome: the EV's time to goal and
progress, and the pair's surrogate safety measures (docs/protocol.md,
"Measures"; names and units: docs/glossary.md).

The loop starts one `Measures` per episode, feeds it once per simulation step
(`observe`) and takes the row's values at the end (`values`). The geometry is
the scenario's, read through its interface: the path coordinate both players
share (`path_m`), the goal (`goal_m`) and the conflict area (`conflict`,
`conflict_zone_m`); and highway-env's: whether the EV's centre lies in the IV's
lane (`in_lane_of`).

- Time to goal: the first time the EV's path position reaches `goal_m`.
- Progress ratio: the EV's progress along its path over what holding its
  initial speed for the episode's duration gives.
- TTC (Hayward 1972): the time until the pair would collide if both kept their
  present speeds along their paths, at every step from the first decision; the
  row keeps the minimum. As in SUMO's SSM device, where the paths merge, a
  pair on one lane is a lead/follow pair (gap over closing speed); otherwise a
  pair heading for the conflict area is on a collision course when the second
  would enter it before the first has left (TTC: the second's time to enter).
- PET (Allen et al. 1978): the time from the first vehicle leaving the conflict
  area to the second reaching it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Motion = tuple[float, float, float]  # path position [m], speed [m/s], length [m]
Zone = tuple[float, float]  # centre positions while a body covers the conflict area


def following_ttc_s(rear: Motion, front: Motion) -> float:
    """Bumper gap over closing speed; 0 when the bodies overlap, inf when the
    rear vehicle is not faster."""
    gap_m = front[0] - rear[0] - 0.5 * (front[2] + rear[2])
    closing_mps = rear[1] - front[1]
    if gap_m <= 0.0:
        return 0.0
    return gap_m / closing_mps if closing_mps > 0.0 else math.inf


def occupancy_s(motion: Motion, zone: Zone) -> tuple[float, float] | None:
    """(entry, exit) times of the zone at the present speed; None once it has
    left; a stopped vehicle enters never, or leaves never if it is inside."""
    s, v, _ = motion
    start, end = zone
    if s >= end:
        return None
    if v <= 0.0:
        return (0.0, math.inf) if s >= start else (math.inf, math.inf)
    return (max(0.0, (start - s) / v), (end - s) / v)


def ttc_s(
    conflict: str, zone: Zone | None, ev: Motion, iv: Motion, one_lane: bool
) -> float:
    """The pair's time to collision at present speeds (inf: no collision course).

    `one_lane`: the EV's centre lies in the IV's lane; where the paths merge,
    the pair then leads and follows; otherwise both head for the area, or cross it."""
    if zone is None or not (math.isfinite(ev[0]) and math.isfinite(iv[0])):
        return math.inf
    if conflict == "merging" and one_lane:
        rear, front = sorted((ev, iv))
        return following_ttc_s(rear, front)
    windows = (occupancy_s(ev, zone), occupancy_s(iv, zone))
    if None in windows:
        return math.inf
    first, second = sorted(windows)
    return second[0] if first[1] > second[0] else math.inf


def pet_s(
    zone: Zone | None,
    time_s: list[float],
    ev: list[Motion],
    iv: list[Motion],
    ev_enters: list[bool],
) -> float:
    """Entry of the second vehicle into the zone minus the exit of the first.

    The EV enters only at steps where `ev_enters` (where the paths merge: in the
    IV's lane). A second vehicle short of the zone when the episode ends is
    extrapolated at its last speed (as TTC assumes). NaN: the first never left,
    or the second stands still or passed the zone without entering it."""
    if zone is None or not time_s:
        return math.nan
    passages = (
        _passage(zone, time_s, ev, ev_enters),
        _passage(zone, time_s, iv, [True] * len(iv)),
    )
    (first_in, first_out), (second_in, _) = sorted(passages)
    return second_in - first_out if math.isfinite(second_in) else math.nan


def _passage(zone, time_s, motions, allowed) -> tuple[float, float]:
    """(entry, exit) times; an entry not seen is extrapolated, an exit not seen
    is NaN (inf, NaN: it never gets there)."""
    start, end = zone
    steps = list(zip(time_s, motions, allowed, strict=True))
    k = next((k for k, (_, m, ok) in enumerate(steps) if ok and m[0] >= start), None)
    if k is None:
        s, v, _ = motions[-1]
        ahead = s < start and v > 0.0
        return (time_s[-1] + (start - s) / v if ahead else math.inf, math.nan)
    out = next((t for t, m, _ in steps[k:] if m[0] >= end), math.nan)
    return (steps[k][0], out)


def in_lane_of(vehicle, other) -> bool:
    """Whether `vehicle`'s centre lies within `other`'s lane (highway-env's lane
    geometry, extended along the lane)."""
    lane = other.lane
    longitudinal, lateral = lane.local_coordinates(vehicle.position)
    return bool(abs(lateral) <= 0.5 * lane.width_at(longitudinal))


@dataclass
class Measures:
    """The per-step record of one episode and the row's measures from it."""

    world: object  # the episode's Scenario
    start_m: float  # the EV's path position at t = 0
    v0_mps: float  # the EV's initial speed
    dt_s: float
    time_s: list[float] = field(default_factory=list)
    ev: list[Motion] = field(default_factory=list)
    iv: list[Motion] = field(default_factory=list)
    ev_in_iv_lane: list[bool] = field(default_factory=list)
    decided: list[bool] = field(default_factory=list)  # after the first decision

    @classmethod
    def start(cls, world, scene, dt_s: float) -> Measures:
        return cls(world, world.path_m(scene.ev), scene.initial.ev_v0_mps, dt_s)

    def observe(self, step: int, scene, decided: bool) -> None:
        """Record the state at the end of simulation step `step`."""
        world = self.world
        self.time_s.append((step + 1) * self.dt_s)
        for motions, vehicle in ((self.ev, scene.ev), (self.iv, scene.iv)):
            motions.append(
                (float(world.path_m(vehicle)), float(vehicle.speed), vehicle.LENGTH)
            )
        self.ev_in_iv_lane.append(in_lane_of(scene.ev, scene.iv))
        self.decided.append(decided)

    def values(self, collided_with_iv: bool) -> dict[str, float]:
        """The row's measures (EpisodeResult fields); a collision with the IV is
        TTC 0 and PET 0."""
        world = self.world
        joined, ttcs = math.nan, []
        for ev, iv, one_lane, decided in zip(
            self.ev, self.iv, self.ev_in_iv_lane, self.decided, strict=True
        ):
            joined = ev[0] if one_lane and math.isnan(joined) else joined
            if decided:
                zone = world.conflict_zone_m(joined)
                ttcs.append(ttc_s(world.conflict, zone, ev, iv, one_lane))
        zone = world.conflict_zone_m(joined)
        merging = world.conflict == "merging"
        enters = self.ev_in_iv_lane if merging else [True] * len(self.ev)
        return {
            "time_to_goal_s": self._time_to_goal_s(),
            "progress_ratio": self._progress_ratio(),
            "min_ttc_s": 0.0 if collided_with_iv else min(ttcs, default=math.nan),
            "pet_s": 0.0
            if collided_with_iv
            else pet_s(zone, self.time_s, self.ev, self.iv, enters),
        }

    def _time_to_goal_s(self) -> float:
        goal_m = self.world.goal_m
        steps = zip(self.time_s, self.ev, strict=True)
        return next((t for t, (s, _, _) in steps if s >= goal_m), math.nan)

    def _progress_ratio(self) -> float:
        """Progress to the last finite path position over v0 times the duration."""
        finite = [s for s, _, _ in self.ev if math.isfinite(s)]
        if not finite:
            return math.nan
        return (finite[-1] - self.start_m) / (self.v0_mps * self.time_s[-1])
