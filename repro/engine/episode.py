"""One episode: a pure function of (run config, scenario, method, IV policy, seed).

Timeline (docs/protocol.md, "The decision loop"): at t = 0 the IV draws its
action and starts it, while the EV drives its approach (holding its initial
speed). At the end of the observation window the EV decides, and again every
policy step if the protocol's loop says so (`Protocol.decides_again`); the
loop's own rules (`repro.engine.safety.guard`) apply to every decision. The
episode ends at a collision, once the scenario's success condition is settled,
or at `max_duration_s`.

Past 300 lines for one reason: the row the loop returns (`EpisodeResult`), the
trace it fills for a recording and the loop itself are read together; the
trace is the next to move into a module of its own.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Generator
from dataclasses import dataclass, field

import numpy as np

from baselines.conflict import GO, YIELD
from ego.policy import Decision
from ego.stream import stream_moving
from repro.config import RunConfig
from repro.engine.fast import adopt
from repro.engine.iv_policies import get_iv_policy
from repro.engine.measures import Measures
from repro.engine.outcomes import classify
from repro.engine.safety import guard
from repro.engine.uncertainty import (
    Actuator,
    IvSchedule,
    Perception,
    jitter_initial,
    randomize_traffic,
)
from repro.methods import get_method
from repro.methods.forced import forced_name
from repro.scenarios import Scene, get_scenario

OFF_ROAD_MARGIN_M = 1.0  # violation: EV centre this far outside its closest lane
STOPPED_MPS = 0.5  # the EV counts as stopped below this speed


@dataclass(frozen=True)
class EpisodeResult:
    """One row of the episodes table (its schema: `repro.table.SCHEMA`)."""

    scenario: str
    method: str
    iv_policy: str
    episode: int
    seed: int
    ev_action: int  # at the first decision; 0 = the table's first action
    iv_action: int  # -1 for the reactive IV
    p00: float  # joint distribution at the first decision (NaN: no game model)
    p01: float
    p10: float
    p11: float
    iv_gate: str  # QG-G4's IV gate at the first decision ("" otherwise)
    n_decisions: int
    outcome: str  # collision | success | failure (repro.engine.outcomes)
    collided_with: str  # "iv", "obstacle", "traffic" or ""
    violation: bool
    headway_m: float  # mean EV-IV centre distance from the first decision to the end
    sim_time_s: float
    time_to_goal_s: float  # when the EV reached the scenario's goal (NaN: never)
    progress_ratio: float  # EV path progress / (v0 * sim_time_s)
    unnecessary_yield: bool  # yielded first, and going at every decision was safe
    min_ttc_s: float  # minimum time-to-collision from the first decision (inf: none)
    pet_s: float  # post-encroachment time at the conflict area (NaN: none)
    ev_start_m: float  # merging: EV x on the ramp; roundabout: EV distance to the entry
    ev_v0_mps: float
    iv_start_m: float  # merging: IV x; roundabout: IV arc length before the entry
    iv_v0_mps: float
    conflict_offset_m: float
    error: str = ""


@dataclass
class Trace:
    """Per-step kinematics, decisions and events of one episode (for the Rerun log)."""

    time_s: list[float] = field(default_factory=list)
    ev: list[tuple[float, float, float, float, float]] = field(default_factory=list)
    iv: list[tuple[float, float, float, float, float]] = field(default_factory=list)
    decisions: list[tuple[float, Decision]] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)  # t, level, text
    perceived: list[tuple[float, ...]] = field(default_factory=list)  # t, x, y, heading
    # of the IV as the EV perceived it at each decision (only when inexact)
    _targets: dict[str, tuple] = field(default_factory=dict, repr=False)

    def record(self, t: float, scene: Scene, accelerations: tuple[float, float]):
        """Append one step; a new target lane on the same road is a lane change."""
        self.time_s.append(t)
        players = (("EV", self.ev, scene.ev), ("IV", self.iv, scene.iv))
        for (name, rows, vehicle), acc in zip(players, accelerations, strict=True):
            x, y = vehicle.position
            rows.append(
                (float(x), float(y), float(vehicle.heading), float(vehicle.speed), acc)
            )
            target = vehicle.target_lane_index
            previous = self._targets.get(name, vehicle.lane_index)
            if target != previous and target[:2] == previous[:2]:
                text = f"lane change start: {name} lane {previous[2]} -> {target[2]}"
                self.events.append((t, "INFO", f"{text} on {target[0]}-{target[1]}"))
            self._targets[name] = target

    def arrays(self) -> dict[str, np.ndarray]:
        """Columns: time_s, and ev/iv as (n, 5) [x, y, heading, speed, acceleration]."""
        return {
            "time_s": np.asarray(self.time_s),
            "ev": np.asarray(self.ev).reshape(-1, 5),
            "iv": np.asarray(self.iv).reshape(-1, 5),
        }


STREAMS = ("initial", "road", "ev", "iv", "seen", "plan")
"""The episode's random streams, in the order `SeedSequence(seed).spawn` makes them:
initial conditions, the road's own generator, the EV's decisions, the IV's
actions, perception, and the plan (onset, switches, initial jitter)."""


def episode_streams(seed: int) -> dict[str, np.random.SeedSequence]:
    """The episode's named seed sequences (`STREAMS`), a pure function of `seed`."""
    return dict(
        zip(STREAMS, np.random.SeedSequence(seed).spawn(len(STREAMS)), strict=True)
    )


def run_episode(
    config: RunConfig,
    scenario: str,
    method: str,
    iv_policy: str,
    seed: int,
    episode: int = 0,
    *,
    trace: Trace | None = None,
) -> EpisodeResult:
    """Simulate one episode driven by `method` and return its row; fill `trace`
    if one is given."""
    policy = get_method(method)
    ev_rng = np.random.default_rng(episode_streams(seed)["ev"])
    loop = episode_loop(
        config,
        scenario,
        method,
        iv_policy,
        seed,
        episode,
        receding=policy.traits.receding,
        trace=trace,
    )
    return drive(loop, lambda seen: policy.decide(seen, ev_rng))


EpisodeLoop = Generator[Scene, Decision, EpisodeResult]
"""An episode in progress: it yields the scene the EV perceives at each decision
time, takes the EV's `Decision` for it, and returns the episode's row."""


def drive(loop: EpisodeLoop, decide: Callable[[Scene], Decision]) -> EpisodeResult:
    """Run `loop` to its end, answering each perceived scene with `decide`."""
    try:
        seen = next(loop)
        while True:
            seen = loop.send(decide(seen))
    except StopIteration as end:
        return end.value


def episode_loop(
    config: RunConfig,
    scenario: str,
    method: str,
    iv_policy: str,
    seed: int,
    episode: int = 0,
    *,
    receding: bool = False,
    trace: Trace | None = None,
    iv_schedule: Callable[..., IvSchedule] = IvSchedule,
) -> EpisodeLoop:
    """One episode as a loop that asks its driver for every EV decision.

    `method` only labels the row; `receding` is the method's `receding` trait,
    which sets the timing under the `per-method` loop; `iv_schedule` builds
    what drives the IV (`IvSchedule`'s arguments; the two-agent environment,
    `repro.envs.parallel`, hands the IV to its agent).
    """
    protocol, uncertain = config.protocol, config.uncertainty
    world = get_scenario(scenario, config)
    iv = get_iv_policy(iv_policy)
    streams = episode_streams(seed)
    iv_rng = np.random.default_rng(streams["iv"])
    plan_rng = np.random.default_rng(streams["plan"])
    dt = 1.0 / protocol.simulation_frequency_hz
    window_s = protocol.observation_window_s

    initial = world.sample_initial(np.random.default_rng(streams["initial"]), window_s)
    initial = jitter_initial(initial, uncertain, plan_rng)
    road_rng = np.random.RandomState(streams["road"].generate_state(1)[0])
    scene = world.build(initial, road_rng, protocol.background_vehicles)
    if protocol.engine == "fast":
        adopt(scene)
    randomize_traffic(scene, uncertain)

    iv_choice = iv.first(world.game, iv_rng)
    schedule = iv_schedule(scene, iv, iv_choice, uncertain, plan_rng, dt)
    perception = Perception(
        uncertain, np.random.default_rng(streams["seen"]), dt, config.estimate
    )
    actuator = Actuator(uncertain)
    measures = Measures.start(world, scene, dt)

    first = None
    ev_choice = None
    n_decisions = 0
    next_decision_s = window_s
    distances: list[float] = []
    violation = False
    success = False
    stopped_s = 0.0
    previous_speeds = (scene.ev.speed, scene.iv.speed)
    n_steps = math.ceil(protocol.max_duration_s * protocol.simulation_frequency_hz)
    step = 0
    for step in range(n_steps):
        t = step * dt
        schedule.step(t)
        perception.record(scene)
        if t >= next_decision_s - 1e-9:
            seen = perception.observe(scene)
            decision = guard((yield seen), seen, config.safety, first=first is None)
            if trace is not None and seen is not scene:
                x, y = seen.iv.position
                trace.perceived.append((t, float(x), float(y), seen.iv.heading))
            n_decisions += 1
            first = first or decision
            if decision.ev_action != ev_choice:
                ev_choice = decision.ev_action
                behaviour = decision.behaviour or world.ev_behaviour(scene, ev_choice)
                actuator.request(t, behaviour)
            if trace is not None:
                trace.decisions.append((t, decision))
                trace.events.append((t, "INFO", f"decision: EV action {ev_choice}"))
            again = protocol.decides_again(receding)
            next_decision_s = (
                t + 1.0 / protocol.policy_frequency_hz if again else math.inf
            )
        actuator.step(scene, t)
        scene.road.act()
        scene.road.step(dt)
        if first is not None:
            distances.append(centre_distance(scene.ev.position, scene.iv.position))
        measures.observe(step, scene, decided=first is not None)
        if trace is not None:
            speeds = (scene.ev.speed, scene.iv.speed)
            accelerations = tuple(
                (b - a) / dt for a, b in zip(previous_speeds, speeds, strict=True)
            )
            trace.record(t + dt, scene, accelerations)
            previous_speeds = speeds
        violation = violation or not scene.ev.lane.on_lane(
            scene.ev.position, margin=OFF_ROAD_MARGIN_M
        )
        if scene.ev.crashed:
            break
        success = world.update_success(scene)
        if world.finished(scene):
            break
        waiting = scene.ev.speed < STOPPED_MPS and not stream_moving(scene, STOPPED_MPS)
        stopped_s = stopped_s + dt if waiting else 0.0
        if stopped_s >= protocol.stuck_after_s:
            break

    outcome = classify(collided=scene.ev.crashed, succeeded=success, violated=violation)
    if trace is not None:
        level = {"collision": "ERROR", "success": "INFO", "failure": "WARN"}[outcome]
        trace.events.append(((step + 1) * dt, level, f"outcome: {outcome}"))
    joint = first.joint if first is not None and first.joint is not None else None
    probs = joint.reshape(4) if joint is not None else np.full(4, np.nan)
    collided_with = _collided_with(scene) if scene.ev.crashed else ""
    yielded = first is not None and first.ev_action == YIELD
    return EpisodeResult(
        scenario=scenario,
        method=method,
        iv_policy=iv_policy,
        episode=episode,
        seed=seed,
        ev_action=first.ev_action if first is not None else -1,
        iv_action=iv_choice,
        p00=float(probs[0]),
        p01=float(probs[1]),
        p10=float(probs[2]),
        p11=float(probs[3]),
        iv_gate=first.detail.get("iv_gate", "") if first is not None else "",
        n_decisions=n_decisions,
        outcome=outcome,
        collided_with=collided_with,
        violation=violation,
        headway_m=mean(distances),
        sim_time_s=(step + 1) * dt,
        **measures.values(collided_with_iv=collided_with == "iv"),
        unnecessary_yield=yielded and _went_safely(config, scenario, iv_policy, seed),
        **{key: float(value) for key, value in dataclasses.asdict(initial).items()},
    )


def _went_safely(config: RunConfig, scenario: str, iv_policy: str, seed: int) -> bool:
    """The ground truth for an EV that yielded: the same episode (seed, IV policy,
    protocol) with the EV going at every decision ends without a collision. The
    safety layer is off in that replay: it would veto the going it is to judge.
    The replay does not depend on the method that yielded, so every method of a
    cell's seed shares it (`_go_is_safe`)."""
    unguarded = dataclasses.replace(config.safety, surrogate="off")
    return _go_is_safe(
        config.protocol,
        tuple(config.scenarios.items()),
        config.uncertainty,
        config.estimate,
        unguarded,
        scenario,
        iv_policy,
        seed,
    )


REPLAYS_REMEMBERED = 1 << 14  # replays a process keeps: a few per seed and scenario


@functools.lru_cache(maxsize=REPLAYS_REMEMBERED)
def _go_is_safe(
    protocol, scenarios, uncertainty, estimate, safety, scenario, iv_policy, seed
) -> bool:
    """Whether the forced-go episode of this config (given by its frozen parts,
    so that it can be a key) and seed ends without a collision: a pure
    function of its arguments, run once per process."""
    config = RunConfig(protocol, dict(scenarios), uncertainty, estimate, safety)
    go = run_episode(config, scenario, forced_name(GO), iv_policy, seed)
    return go.outcome != "collision"


def _collided_with(scene: Scene) -> str:
    if scene.iv.crashed and not any(
        v.crashed for v in scene.road.vehicles if v not in (scene.ev, scene.iv)
    ):
        return "iv"
    if any(o.crashed for o in scene.road.objects):
        return "obstacle"
    return "traffic"


FIELDS = tuple(f.name for f in dataclasses.fields(EpisodeResult))


def mean(values: list[float]) -> float:
    """The mean of `values` (NaN if none) from their correctly rounded sum
    (`math.fsum`), the same on every CPU: numpy's pairwise sum takes a
    different SIMD path on different CPUs and may differ in the last bits."""
    return math.fsum(values) / len(values) if values else math.nan


def centre_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance of two 2-D positions in plain float arithmetic, so the
    same on every CPU (BLAS's dot, which `numpy.linalg.norm` uses, may fuse the
    multiply-add on one machine and not on another)."""
    (ax, ay), (bx, by) = a.tolist(), b.tolist()
    dx, dy = ax - bx, ay - by
    return math.sqrt(dx * dx + dy * dy)
