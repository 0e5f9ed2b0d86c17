"""One scenario as a PettingZoo `ParallelEnv` with the EV and the IV as agents.

The same episode as a run (`repro.engine.episode.episode_loop`), with the IV
handed to an agent (`AgentSchedule`) instead of an IV policy: both agents
choose one of their two game actions at the protocol's decision times, at the
same time, as in the paper's simultaneous game. Before its first action the
IV drives its approach, holding its initial speed as the EV does (so the
observation window shows no IV action); it has no onset delay or switches of
its own. Each agent observes the kinematics table (`ego.observation`) from
its own seat: the EV what it perceives (the protocol's noise and latency),
the IV the scene as it is.

Rewards are paid at the episode's end (`repro.envs.driving.Reward`): the EV's
by default as in the single-agent environment, the IV's only -1 for a
collision. ``step`` also takes a `Decision` for the EV (a method's whole
decision); `MethodAgent` lets any registered method drive the EV, and an IV
policy or a game-model method (drawing from the IV's marginal of its joint)
drive the IV.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ego import observation
from ego.behaviours import Hold
from ego.policy import Decision
from repro.config import RunConfig
from repro.engine.episode import EpisodeResult, episode_loop, episode_streams
from repro.engine.iv_policies import REACTIVE_ACTION, get_iv_policy
from repro.engine.uncertainty import IvSchedule
from repro.envs.driving import (
    AGENT_LABEL,
    SEED_BOUND,
    EnvError,
    Reward,
    as_reward,
    episode_info,
    scenario_setup,
    truncated,
)
from repro.methods import get_method

AGENTS = ("ev", "iv")
IV_REWARD = Reward(success=0.0, collision=-1.0, failure=0.0, per_second=0.0)
OPENING_IV_POLICY = "uniform"  # the run's IV, whose draw the agent's IV replaces


class AgentSchedule(IvSchedule):
    """The IV as an agent drives it: its approach until its first action, then
    each action from the decision time it is played."""

    def __init__(self, scene, policy, first, u, rng, dt):
        super().__init__(scene, policy, first, u, rng, dt)
        scene.iv.behaviour = Hold(scene.initial.iv_v0_mps)
        self.first_played: int | None = None

    def step(self, t: float) -> None:
        """Nothing of its own: no onset delay, no switches."""

    def play(self, action: int) -> None:
        if self.first_played is None:
            self.first_played = action
        elif action == self.action:
            return
        self.action = action
        self._act()


class DrivingParallelEnv(ParallelEnv):
    """A scenario of the registry under a protocol, two agents (module docstring)."""

    metadata = {"name": "qgame_driving_v0", "render_modes": []}
    possible_agents = list(AGENTS)

    def __init__(
        self,
        scenario: str = "merging",
        protocol: str | Path | None = None,
        config: str | Path | RunConfig | None = None,
        overrides: Mapping[str, object] | None = None,
        receding: bool = False,
        rewards: Mapping[str, Reward | Mapping[str, float]] | None = None,
        traffic: int = observation.TRAFFIC_VEHICLES,
    ):
        self.config, self._observation_space = scenario_setup(
            scenario, config, protocol, overrides, traffic
        )
        unknown = sorted(set(rewards or {}) - set(AGENTS))
        if unknown:
            raise EnvError(f"rewards.{unknown[0]}: unknown agent; allowed: ev, iv")
        self.scenario, self.receding, self.traffic = scenario, receding, traffic
        defaults = {"ev": Reward(), "iv": IV_REWARD}
        self.rewards = {
            agent: as_reward((rewards or {}).get(agent), defaults[agent])
            for agent in AGENTS
        }
        self._action_spaces = {agent: spaces.Discrete(2) for agent in AGENTS}
        self.agents: list[str] = []
        self.perceived = None  # the scene the EV perceives at this decision
        self.row: EpisodeResult | None = None
        self._loop = None
        self._iv: AgentSchedule | None = None
        self.episode_seed: int | None = None
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start the episode with seed `seed` (the run's episode of that seed,
        with the IV an agent); drawn from the environment's generator if None."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        else:
            seed = int(self._rng.integers(SEED_BOUND))
        self.episode_seed = seed
        self.row, self.agents = None, list(AGENTS)

        def schedule(*args) -> AgentSchedule:
            self._iv = AgentSchedule(*args)
            return self._iv

        self._loop = episode_loop(
            self.config,
            self.scenario,
            AGENT_LABEL,
            OPENING_IV_POLICY,
            seed,
            int((options or {}).get("episode", 0)),
            receding=self.receding,
            iv_schedule=schedule,
        )
        observations = self._advance(lambda: next(self._loop))
        return observations, {agent: {} for agent in AGENTS}

    def step(self, actions: Mapping[str, object]):
        """Both agents act at this decision time (the EV's may be a `Decision`)."""
        if not self.agents:
            raise EnvError("step: the episode has ended: call reset()")
        missing = [a for a in AGENTS if a not in actions]
        if missing:
            raise EnvError(f"step: no action for agent {missing[0]!r}")
        ev = actions["ev"]
        for agent in AGENTS if not isinstance(ev, Decision) else ("iv",):
            if not self.action_space(agent).contains(actions[agent]):
                raise EnvError(
                    f"step: {agent}'s action {actions[agent]!r} is not 0 or 1"
                )
        if self.row is None:
            self._iv.play(int(actions["iv"]))
            decision = ev if isinstance(ev, Decision) else Decision(int(ev))
            observations = self._advance(lambda: self._loop.send(decision))
            if self.row is None:
                zero = {agent: 0.0 for agent in AGENTS}
                no = {agent: False for agent in AGENTS}
                empty = {agent: {} for agent in AGENTS}
                return observations, zero, no, dict(no), empty
        return self._finish()

    @property
    def true_scene(self):
        """The scene as it is (the IV's view), at this decision."""
        return self._iv.scene

    def _advance(self, resume) -> dict[str, np.ndarray]:
        try:
            self.perceived = resume()
        except StopIteration as end:
            self.perceived, self.row = None, self._labelled(end.value)
            zeros = np.zeros(self._observation_space.shape, np.float32)
            return {agent: zeros for agent in AGENTS}
        return {
            "ev": observation.observe(self.perceived, "ev", self.traffic),
            "iv": observation.observe(self.true_scene, "iv", self.traffic),
        }

    def _labelled(self, row: EpisodeResult) -> EpisodeResult:
        """The row with the agent's IV: its first action, not the opening draw."""
        first = self._iv.first_played
        action = REACTIVE_ACTION if first is None else first
        return dataclasses.replace(row, iv_policy=AGENT_LABEL, iv_action=action)

    def _finish(self):
        row = self.row
        done = truncated(row, self.config)
        info = {
            "outcome": row.outcome,
            "joint_action": (row.ev_action, row.iv_action),
            "episode": episode_info(row),
        }
        zeros = np.zeros(self._observation_space.shape, np.float32)
        self.agents = []
        return (
            {agent: zeros for agent in AGENTS},
            {agent: float(self.rewards[agent](row)) for agent in AGENTS},
            {agent: not done for agent in AGENTS},
            {agent: done for agent in AGENTS},
            {agent: dict(info) for agent in AGENTS},
        )


class MethodAgent:
    """A registered method playing one seat of the two-agent environment.

    The EV: any method, deciding on the scene the EV perceives with the
    episode's EV generator (as in a run); `act` gives its whole `Decision`.
    The IV: an IV policy (`uniform`, `mixed`, `forced-0`, `forced-1`) or a
    game-model method, whose action is drawn from the IV's marginal of the
    joint the method gives at this decision, with the episode's IV generator.
    """

    def __init__(self, name: str, agent: str):
        if agent not in AGENTS:
            raise EnvError(f"agent: expected ev or iv, got {agent!r}")
        self.name, self.agent = name, agent
        self.iv_policy = _iv_policy(name) if agent == "iv" else None
        if self.iv_policy is not None and self.iv_policy.first_probability is None:
            raise EnvError(f"{name}: the IV policy has no game action to play")
        self.method = None if self.iv_policy is not None else get_method(name)
        if (
            agent == "iv"
            and self.iv_policy is None
            and not self.method.traits.game_model
        ):
            raise EnvError(
                f"{name}: only an IV policy or a game-model method can drive the IV"
            )
        self.rng = np.random.default_rng()

    def reset(self, seed: int) -> None:
        """The episode's own generator for this seat (`episode_streams`)."""
        self.rng = np.random.default_rng(episode_streams(seed)[self.agent])

    def act(self, env: DrivingParallelEnv):
        if self.agent == "ev":
            return self.method.decide(env.perceived, self.rng)
        game = env.true_scene.scenario.game
        if self.iv_policy is not None:
            return self.iv_policy.first(game, self.rng)
        joint = self.method.decide(env.perceived, self.rng).joint
        return int(self.rng.random() >= joint.sum(axis=0)[0])


def _iv_policy(name: str):
    """The IV policy called `name`, None if there is none."""
    try:
        return get_iv_policy(name)
    except ValueError:
        return None


def parallel_env(scenario: str = "merging", **kwargs) -> DrivingParallelEnv:
    """PettingZoo's conventional constructor name."""
    return DrivingParallelEnv(scenario, **kwargs)
