"""The two-agent PettingZoo environment: PettingZoo's own tests, the IV as an
agent, and registered methods in either seat."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from ego.policy import Decision
from repro.config import SCENARIOS, protocol_presets
from repro.envs.driving import EnvError
from repro.envs.parallel import DrivingParallelEnv, MethodAgent, parallel_env


@pytest.mark.parametrize("preset", sorted(protocol_presets()))
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_scenario_and_preset_passes_the_parallel_api_test(scenario, preset):
    parallel_api_test(parallel_env(scenario, protocol=preset), num_cycles=100)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_the_same_seed_gives_the_same_episode(scenario):
    parallel_seed_test(
        lambda: DrivingParallelEnv(scenario, protocol="uncertain", receding=True),
        num_cycles=100,
    )


def _play(env, seed, ev, iv):
    """Run one episode with constant actions; the final infos."""
    env.reset(seed=seed)
    infos = {}
    while env.agents:
        *_, infos = env.step({"ev": ev, "iv": iv})
    return infos


def test_the_ivs_action_is_the_agents():
    env = DrivingParallelEnv("merging")
    for iv in (0, 1):
        row = _play(env, 3, 0, iv)["iv"]["episode"]
        assert (row["iv_action"], row["iv_policy"]) == (iv, "agent")
    assert _play(env, 3, 0, 0)["ev"] != _play(env, 3, 0, 1)["ev"]


def test_the_iv_holds_its_approach_until_its_first_action():
    env = DrivingParallelEnv("roundabout")
    env.reset(seed=8)
    iv = env.true_scene.iv
    assert iv.speed == pytest.approx(env.true_scene.initial.iv_v0_mps, abs=1e-6)
    assert env.perceived.extras["iv_window_acceleration_mps2"] == pytest.approx(
        0.0, abs=1e-6
    )


def test_the_observations_are_each_agents_own():
    env = DrivingParallelEnv("merging", protocol="noisy-perception")
    obs, _ = env.reset(seed=1)
    ev, iv = env.true_scene.ev, env.true_scene.iv
    assert obs["ev"][0, 1] == pytest.approx(ev.position[0] / 400.0, abs=1e-6)
    assert obs["iv"][0, 1] == pytest.approx(iv.position[0] / 400.0, abs=1e-6)
    # the EV sees the IV with noise, the IV sees the EV as it is
    truth = (iv.position[0] - ev.position[0]) / 100.0
    assert obs["iv"][1, 1] == pytest.approx(-truth, abs=1e-6)
    assert obs["ev"][1, 1] != pytest.approx(truth, abs=1e-6)


def test_rewards_are_paid_at_the_end_per_agent():
    env = DrivingParallelEnv("merging", rewards={"iv": {"collision": -5.0}})
    assert env.rewards["iv"].success == 0.0  # laid over the IV's default
    env.reset(seed=0)
    _, rewards, terminations, truncations, infos = env.step({"ev": 0, "iv": 0})
    outcome = infos["ev"]["outcome"]
    assert rewards["iv"] == (-5.0 if outcome == "collision" else 0.0)
    assert env.agents == [] and (terminations["ev"] or truncations["ev"])


def test_registered_methods_drive_either_seat():
    env = DrivingParallelEnv("merging", receding=True)
    ev, iv = MethodAgent("idm", "ev"), MethodAgent("forced-1", "iv")
    env.reset(seed=4)
    ev.reset(4)
    iv.reset(4)
    steps = 0
    while env.agents:
        action = ev.act(env)
        assert isinstance(action, Decision)
        *_, infos = env.step({"ev": action, "iv": iv.act(env)})
        steps += 1
    assert steps > 1 and infos["iv"]["joint_action"][1] == 1


def test_a_game_model_in_the_iv_seat_draws_from_its_ivs_marginal():
    """cg-ms's IV plays its first action with the mixed-strategy probability."""
    from qgame import MERGING, mixed_strategy

    env = DrivingParallelEnv("merging")
    agent = MethodAgent("cg-ms", "iv")
    draws = []
    for seed in range(200):
        env.reset(seed=seed)
        agent.reset(seed)
        draws.append(agent.act(env))
    share = 1.0 - np.mean(draws)
    assert share == pytest.approx(mixed_strategy(MERGING).iv_first, abs=0.1)


@pytest.mark.parametrize(
    ("name", "agent", "match"),
    [
        ("reactive", "iv", "no game action"),
        ("idm", "iv", "only an IV policy or a game-model method"),
        ("idm", "pedestrian", "agent: expected ev or iv"),
    ],
)
def test_a_seat_a_method_cannot_take_is_refused(name, agent, match):
    with pytest.raises(EnvError, match=match):
        MethodAgent(name, agent)


def test_bad_actions_and_keywords_are_refused():
    env = DrivingParallelEnv("merging")
    env.reset(seed=0)
    with pytest.raises(EnvError, match="no action for agent 'iv'"):
        env.step({"ev": 0})
    with pytest.raises(EnvError, match="iv's action 3 is not 0 or 1"):
        env.step({"ev": 0, "iv": 3})
    with pytest.raises(EnvError, match="rewards.pedestrian: unknown agent"):
        DrivingParallelEnv("merging", rewards={"pedestrian": None})
    with pytest.raises(EnvError, match="traffic: expected an integer >= 0"):
        DrivingParallelEnv("merging", traffic=-1)
    with pytest.raises(ValueError, match="scenario: unknown 'nowhere'"):
        DrivingParallelEnv("nowhere")
