"""COR-MP, reconstructed: a Conservation-of-Resources maneuver planner.

RECONSTRUCTION. Source outline: Essalmi, Garrido & Nashashibi, "COR-MP:
Conservation of Resources Model for Maneuver Planning", IEEE ICCP 2024
(arXiv 2410.19510). Its code is not public and only its outline is: a 5-tuple
(A, T, S, w, mu) of maneuvers, resource types, resource states, weights and a
profit value per maneuver, resting on Conservation of Resources theory
(Hobfoll 1989: a loss weighs more than an equal gain). Every formula below is
this project's own; `docs/baselines.md` states each one and why.

Steps, every policy step:
1. for each maneuver a in A = {go, yield}, predict the next `horizon_s` by
   simulating a copy of the scene: the EV under a's behaviour, the IV holding
   its current speed (the paper's "unilateral" assumption);
2. for each resource k (safety, comfort, objective, a-priori lane, energy),
   compute its change d_k(a) from the reference state (a number in [-1, 1]);
3. value each change with loss aversion: u(d) = d if d >= 0 else lambda * d;
4. mu(a) = sum_k w_k u(d_k(a)); choose argmax mu, the yield maneuver on ties.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from baselines.conflict import GO, YIELD, current_action
from baselines.drivers import LENGTH_M
from ego.behaviours import Hold, YieldTo
from ego.policy import Decision, Traits
from ego.scene import Scene
from ego.twin import twin

RESOURCES = ("safety", "comfort", "objective", "lane", "energy")


@dataclass(frozen=True)
class CorMpParameters:
    """Horizon, loss aversion, weights and the scales that make resources unitless."""

    horizon_s: float = 3.0  # prediction horizon
    step_s: float = 1.0 / 15.0  # prediction step (highway-env's default rate)
    loss_aversion: float = 2.25  # lambda (Tversky & Kahneman 1992)
    weight_safety: float = 0.5
    weight_comfort: float = 0.1
    weight_objective: float = 0.2
    weight_lane: float = 0.15
    weight_energy: float = 0.05
    jam_distance_m: float = 2.0  # s0 of the safe gap (Treiber et al. 2000)
    time_headway_s: float = 1.6  # T of the safe gap (Treiber et al. 2000)
    comfort_acceleration_mps2: float = 2.0  # |a| at which comfort is used up
    lane_width_m: float = 4.0  # highway-env's lane width
    commit_deceleration_mps2: float = 4.0  # point of no return (as IDM, MOBIL)

    def weights(self) -> dict[str, float]:
        return {name: getattr(self, f"weight_{name}") for name in RESOURCES}


@dataclass
class Prediction:
    """A predicted EV trajectory with the IV's along-path position beside it."""

    time_s: np.ndarray
    ev_path_m: np.ndarray  # EV along-path position
    ev_speed_mps: np.ndarray
    ev_heading_rad: np.ndarray
    ev_lane_offset_m: np.ndarray  # lateral distance to the a-priori lane
    iv_path_m: np.ndarray
    shared: np.ndarray  # bool: EV on (or changing into) the IV's path
    crashed: bool


def predict(scene: Scene, action: int, params: CorMpParameters) -> Prediction:
    """Simulate a copy of `scene` for `horizon_s` with the EV playing `action`."""
    ahead = twin(scene)
    behaviour = scene.scenario.ev_behaviour(ahead, action)
    if (
        isinstance(behaviour, YieldTo)
        and isinstance(scene.ev.behaviour, YieldTo)
        and scene.ev.behaviour.released
    ):
        behaviour.released = True
    ahead.ev.behaviour = behaviour
    ahead.iv.behaviour = Hold(float(ahead.iv.speed))
    n = max(1, round(params.horizon_s / params.step_s))
    rows = [_row(ahead)]
    for _ in range(n):
        ahead.road.act()
        ahead.road.step(params.step_s)
        rows.append(_row(ahead))
        if ahead.ev.crashed:
            break
    columns = [np.asarray(column) for column in zip(*rows, strict=True)]
    return Prediction(
        np.arange(len(rows)) * params.step_s, *columns[:6], ahead.ev.crashed
    )


def _row(scene: Scene) -> tuple:
    ev = scene.ev
    offset = scene.scenario.lane_offset_m(ev)
    return (
        scene.scenario.path_m(ev),
        float(ev.speed),
        float(ev.heading),
        float(offset),
        scene.scenario.path_m(scene.iv),
        scene.scenario.on_shared_path(ev),
    )


def resource_changes(
    scene: Scene, prediction: Prediction, params: CorMpParameters
) -> dict[str, float]:
    """The change of each resource from its reference, each in [-1, 1].

    - safety: level = clip((d - L) / (s0 + v T), 0, 1), d the EV-IV distance
      along the shared path while the EV is on it (1 off it, 0 on a crash);
      change = min over the horizon minus the level now;
    - comfort: level = 1 - clip(max |a| / a_comfort, 0, 1), |a| from
      longitudinal and lateral (v * yaw rate) acceleration; reference 1;
    - objective: extra progress towards the goal over holding the current
      speed, divided by v0 * horizon, clipped to [-1, 1];
    - lane: level = 1 - clip(lateral distance to the a-priori lane / lane
      width, 0, 1); change = level at the horizon minus level now;
    - energy: level = 1 - clip(work / (v0^2 / 2), 0, 1), work the integral of
      |a v| dt per unit mass (traction and braking alike); reference 1.
    """
    p = prediction
    dt = params.step_s
    v0 = float(scene.initial.ev_v0_mps)
    safety = _safety_levels(p, params)
    safety_now = safety[0]
    safety_min = 0.0 if p.crashed else float(safety.min())

    a_long = np.diff(p.ev_speed_mps) / dt
    yaw_rate = np.diff(np.unwrap(p.ev_heading_rad)) / dt
    a_lat = p.ev_speed_mps[1:] * yaw_rate
    a_total = np.hypot(a_long, a_lat)
    peak = float(a_total.max()) if a_total.size else 0.0
    comfort = 1.0 - min(peak / params.comfort_acceleration_mps2, 1.0)

    horizon_s = float(p.time_s[-1]) if p.time_s.size > 1 else dt
    goal = scene.scenario.goal_m
    advance = min(p.ev_path_m[-1], goal) - min(p.ev_path_m[0], goal)
    status_quo = min(p.ev_speed_mps[0] * horizon_s, goal - min(p.ev_path_m[0], goal))
    objective = float(np.clip((advance - status_quo) / (v0 * horizon_s), -1.0, 1.0))

    lane_now, lane_end = 1.0 - np.clip(
        p.ev_lane_offset_m[[0, -1]] / params.lane_width_m, 0.0, 1.0
    )

    work = float(np.sum(np.abs(a_long * p.ev_speed_mps[1:])) * dt)
    energy = 1.0 - min(work / (0.5 * v0**2), 1.0)
    return {
        "safety": safety_min - safety_now,
        "comfort": comfort - 1.0,
        "objective": objective,
        "lane": float(lane_end - lane_now),
        "energy": energy - 1.0,
    }


def _safety_levels(p: Prediction, params: CorMpParameters) -> np.ndarray:
    distance = np.abs(p.iv_path_m - p.ev_path_m)
    distance = np.where(np.isfinite(distance), distance, np.inf)
    safe_gap = params.jam_distance_m + p.ev_speed_mps * params.time_headway_s
    level = np.clip((distance - LENGTH_M) / safe_gap, 0.0, 1.0)
    return np.where(p.shared, level, 1.0)


def value(change: float, loss_aversion: float) -> float:
    """Loss-averse value of a resource change: losses weigh `loss_aversion` times."""
    return change if change >= 0.0 else loss_aversion * change


def profit(changes: dict[str, float], params: CorMpParameters) -> float:
    """mu: the weighted sum of the valued resource changes."""
    weights = params.weights()
    return sum(weights[k] * value(changes[k], params.loss_aversion) for k in RESOURCES)


@dataclass(frozen=True)
class CorMpPolicy:
    """COR-MP reconstruction: argmax of the loss-averse resource profit mu."""

    name: str = "cor-mp"
    description: str = (
        "COR-MP (Essalmi et al. 2024), a RECONSTRUCTION from its public outline: "
        "loss-averse resource profit over a 3 s prediction"
    )
    traits: Traits = Traits(receding=True, observes_iv=True, paper_label="COR-MP")
    parameters: CorMpParameters = field(default_factory=CorMpParameters)

    def decide(self, scene, rng: np.random.Generator) -> Decision:
        current = current_action(scene)
        if scene.scenario.committed(scene, self.parameters.commit_deceleration_mps2):
            return Decision(current, detail={"committed": True})
        mu = {}
        for action in (GO, YIELD):
            prediction = predict(scene, action, self.parameters)
            mu[action] = profit(
                resource_changes(scene, prediction, self.parameters), self.parameters
            )
        action = GO if mu[GO] > mu[YIELD] + 1e-9 else YIELD
        return Decision(action, detail={"mu_go": mu[GO], "mu_yield": mu[YIELD]})

    def params(self) -> dict:
        return asdict(self.parameters)
