"""One scenario under one protocol as a Gymnasium environment.

It wraps the runner's own episode (`repro.engine.episode.episode_loop`), so
``reset(seed=s)`` starts exactly the episode a run gives the seed s (episode i
of a run with root seed r has the seed `repro.execution.tasks.episode_seed(r,
i)`), and a step is the EV's decision at one of the protocol's decision times:
once per episode at the end of the observation window under `once`, every
policy step under `receding` (or with ``receding=True``). The observation is
the perceived scene as a kinematics table (`ego.observation`); the
action is one of `repro.envs.actions.ACTIONS`; `step_decision` takes a
method's whole `Decision` instead (its joint, its own behaviour), which is
how a method drives the environment exactly as it drives a run.

Reward (`Reward`): paid at the episode's end, the outcome's value plus
`per_second` times the simulated time. ``terminated``: the episode ended by
the scenario's or the protocol's rules (collision, success settled, stuck);
``truncated``: it ran to the protocol's `max_duration_s` without either a
collision or a success. The final step's ``info`` holds ``outcome``,
``joint_action`` (EV, IV: their first actions, -1 for none) and ``episode``,
the row the runner writes (every metric of the episodes table, NaN given as
None); the final observation is all zeros, since no decision follows.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import gymnasium
import numpy as np
from gymnasium import spaces

from ego import observation
from ego.policy import Decision
from repro.config import RunConfig, load_config, with_overrides
from repro.engine.episode import EpisodeResult, Trace, episode_loop
from repro.engine.iv_policies import get_iv_policy
from repro.envs.actions import ACTIONS, Actions, action_space

AGENT_LABEL = "agent"  # the `method` column of an episode the environment drives
SEED_BOUND = 2**63  # seeds drawn for reset() without a seed: [0, 2**63)


class EnvError(ValueError):
    """A keyword of an environment that is not allowed."""


@dataclass(frozen=True)
class Reward:
    """The episode's reward: its outcome's value plus `per_second` x its time."""

    success: float = 1.0
    collision: float = -1.0
    failure: float = 0.0
    per_second: float = -0.02  # the cost of time: a success sooner is worth more

    def __call__(self, row: EpisodeResult) -> float:
        value = {"success": self.success, "collision": self.collision}
        return value.get(row.outcome, self.failure) + self.per_second * row.sim_time_s


def run_config(
    config: str | Path | RunConfig | None = None,
    protocol: str | Path | None = None,
    overrides: Mapping[str, object] | None = None,
) -> RunConfig:
    """The run config of an environment: a run-config file (or object), a
    protocol preset (name or file) over it, then `section.key` overrides."""
    if isinstance(config, RunConfig):
        if protocol is not None:
            raise EnvError("protocol: give it in the RunConfig, or a config file")
        return with_overrides(config, overrides or {})
    return with_overrides(load_config(config, protocol), overrides or {})


def scenario_setup(
    scenario: str,
    config: str | Path | RunConfig | None,
    protocol: str | Path | None,
    overrides: Mapping[str, object] | None,
    traffic: int,
) -> tuple[RunConfig, spaces.Box]:
    """An environment's run config (`run_config`) and observation space, with
    `scenario` and `traffic` checked: one error line naming the bad one."""
    run = run_config(config, protocol, overrides)
    run.scenario(scenario)  # a ConfigError naming the allowed ones
    if not isinstance(traffic, int) or traffic < 0:
        raise EnvError(f"traffic: expected an integer >= 0, got {traffic!r}")
    return run, spaces.Box(-1.0, 1.0, observation.shape(traffic), np.float32)


def truncated(row: EpisodeResult, config: RunConfig) -> bool:
    """Whether the episode ran out of time, neither collided nor succeeded."""
    timed_out = row.sim_time_s >= config.protocol.max_duration_s - 1e-9
    return timed_out and row.outcome == "failure"


class DrivingEnv(gymnasium.Env):
    """A scenario of the registry under a protocol (see the module docstring)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: str = "merging",
        protocol: str | Path | None = None,
        config: str | Path | RunConfig | None = None,
        overrides: Mapping[str, object] | None = None,
        iv_policy: str = "uniform",
        action: str = "discrete",
        receding: bool = False,
        reward: Reward | Mapping[str, float] | None = None,
        traffic: int = observation.TRAFFIC_VEHICLES,
        record_trace: bool = False,
        label: str = AGENT_LABEL,
    ):
        self.config, self.observation_space = scenario_setup(
            scenario, config, protocol, overrides, traffic
        )
        get_iv_policy(iv_policy)
        if action not in ACTIONS:
            raise EnvError(
                f"action: expected one of {', '.join(ACTIONS)}, got {action!r}"
            )
        self.scenario, self.iv_policy, self.kind = scenario, iv_policy, action
        self.receding, self.traffic, self.record_trace = receding, traffic, record_trace
        self.label = label  # the row's `method` column
        self.reward = as_reward(reward, Reward())
        self.action_space = action_space(action)
        self.perceived = None  # the scene the EV perceives at this decision
        self.trace: Trace | None = None
        self.row: EpisodeResult | None = None
        self.episode_seed: int | None = None
        self._loop = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start the episode with seed `seed` (drawn from the environment's
        generator if None); ``options={"episode": i}`` labels its row."""
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(SEED_BOUND))
        self.episode_seed = seed
        episode = int((options or {}).get("episode", 0))
        self.trace = Trace() if self.record_trace else None
        self.row = None
        protocol = self.config.protocol
        delay_steps = round(
            self.config.uncertainty.ev_actuation_delay_s
            * protocol.simulation_frequency_hz
        )
        self._actions = Actions(self.kind, delay_steps)
        self._loop = episode_loop(
            self.config,
            self.scenario,
            self.label,
            self.iv_policy,
            seed,
            episode,
            receding=self.receding,
            trace=self.trace,
        )
        return self._advance(lambda: next(self._loop)), {}

    def step(self, action):
        """The EV plays `action` at this decision time (an acceleration is
        clipped to the action space's bounds)."""
        if isinstance(self.action_space, spaces.Box):
            action = np.clip(
                np.asarray(action, np.float32).reshape(self.action_space.shape),
                self.action_space.low,
                self.action_space.high,
            )
        elif not self.action_space.contains(action):
            raise EnvError(f"action: {action!r} is not in {self.action_space}")
        self._check_running()
        if self.row is not None:  # the episode ended before its first decision
            return self._finish()
        return self.step_decision(self._actions.decision(action, self.perceived))

    def step_decision(self, decision: Decision):
        """The EV plays a method's whole `decision` at this decision time."""
        self._check_running()
        if self.row is None:
            obs = self._advance(lambda: self._loop.send(decision))
            if self.row is None:
                return obs, 0.0, False, False, {}
        return self._finish()

    def _check_running(self) -> None:
        if self._loop is None:
            raise EnvError("step: the episode has ended (or not begun): call reset()")

    def _advance(self, resume) -> np.ndarray:
        """Run to the next decision time; its observation (zeros at the end)."""
        try:
            self.perceived = resume()
        except StopIteration as end:
            self.perceived, self.row = None, end.value
            return np.zeros(self.observation_space.shape, np.float32)
        return observation.observe(self.perceived, "ev", self.traffic)

    def _finish(self):
        row = self.row
        self._loop = None
        info = {
            "outcome": row.outcome,
            "joint_action": (row.ev_action, row.iv_action),
            "episode": episode_info(row),
        }
        done = truncated(row, self.config)
        zeros = np.zeros(self.observation_space.shape, np.float32)
        return zeros, float(self.reward(row)), not done, done, info


def episode_info(row: EpisodeResult) -> dict:
    """The row as a dict, NaN (not applicable) as None: equal rows give equal
    dicts, as Gymnasium's determinism checks need."""
    return {
        key: None if isinstance(value, float) and math.isnan(value) else value
        for key, value in dataclasses.asdict(row).items()
    }


def as_reward(reward, default: Reward) -> Reward:
    """A `Reward`, or a mapping of some of its fields laid over `default`."""
    if reward is None or isinstance(reward, Reward):
        return reward or default
    if isinstance(reward, Mapping):
        known = [f.name for f in dataclasses.fields(Reward)]
        unknown = sorted(set(reward) - set(known))
        if unknown:
            raise EnvError(f"reward.{unknown[0]}: unknown; allowed: {', '.join(known)}")
        values = {k: float(v) for k, v in reward.items()}
        if not all(math.isfinite(v) for v in values.values()):
            raise EnvError("reward: every value must be finite")
        return dataclasses.replace(default, **values)
    raise EnvError(f"reward: expected a Reward or a mapping, got {reward!r}")
