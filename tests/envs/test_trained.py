"""Trained policies as methods: the shipped `learned` policy's numpy inference
against the actions stored when it was trained, and `policy:PATH` files."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ego import observation
from repro import cli
from repro.config import load_config
from repro.engine.episode import run_episode
from repro.envs.driving import DrivingEnv
from repro.methods import MethodError, get_method, is_learned, shipped_policies
from repro.methods.trained import SHIPPED, Network, trained_policy, write

CHECK_FILE = Path(__file__).with_name("learned_check.npz")
MAX_BYTES = 1_000_000


def test_the_shipped_policy_is_small_and_a_method():
    assert shipped_policies() == ["learned"]
    assert SHIPPED["learned"].stat().st_size <= MAX_BYTES
    policy = get_method("learned")
    assert policy.traits.learned and is_learned("learned") and not is_learned("idm")
    trained_on = policy.params()["trained_on"]
    assert trained_on["protocol"] == "uncertain"
    assert set(policy.networks) == {"merging", "roundabout"}


@pytest.mark.parametrize("scenario", ["merging", "roundabout"])
def test_numpy_inference_gives_the_stored_actions(scenario):
    """The exported network reproduces stable-baselines3's actions and Q-values."""
    stored = np.load(CHECK_FILE)
    obs = stored[f"{scenario}/obs"]
    network = get_method("learned").networks[scenario]
    np.testing.assert_allclose(
        network.outputs(obs.reshape(len(obs), -1)), stored[f"{scenario}/q"], rtol=1e-5,
        atol=1e-6,
    )  # fmt: skip
    actions = [network.action(o) for o in obs]
    np.testing.assert_array_equal(actions, stored[f"{scenario}/actions"])


@pytest.mark.parametrize("scenario", ["merging", "roundabout"])
def test_the_stored_observations_are_the_environments(scenario):
    """The check file's observations are what the environment gives today."""
    stored = np.load(CHECK_FILE)[f"{scenario}/obs"]
    env = DrivingEnv(scenario, protocol="uncertain")
    for seed in (0, 5, len(stored) - 1):
        np.testing.assert_array_equal(env.reset(seed=seed)[0], stored[seed])


def test_the_learned_policy_runs_an_episode_as_a_method():
    config = load_config(protocol="uncertain")
    row = run_episode(config, "roundabout", "learned", "uniform", seed=3)
    assert row.method == "learned" and row.error == ""
    assert row.outcome in ("collision", "success", "failure")
    assert row.ev_action in (0, 1) and row.n_decisions == 1


def test_inference_needs_neither_torch_nor_an_rl_library():
    code = (
        "import sys\n"
        "from repro.config import load_config\n"
        "from repro.engine.episode import run_episode\n"
        "run_episode(load_config(protocol='uncertain'), 'merging', 'learned', "
        "'uniform', 0)\n"
        "found = {'torch', 'stable_baselines3'} & set(sys.modules)\n"
        "assert not found, found\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def _network(inputs: int, rng) -> Network:
    """A random tanh network: inputs -> 8 -> 2."""
    return Network(
        (rng.normal(size=(8, inputs)).astype(np.float32),
         rng.normal(size=(2, 8)).astype(np.float32)),
        (rng.normal(size=8).astype(np.float32), rng.normal(size=2).astype(np.float32)),
        "tanh",
    )  # fmt: skip


def test_a_written_policy_file_plays_its_networks_argmax(tmp_path):
    rng = np.random.default_rng(0)
    inputs = int(np.prod(observation.shape(2)))
    network = _network(inputs, rng)
    path = tmp_path / "mine.npz"
    write(path, {"merging": network}, 2, True, {"algorithm": "by hand"})
    policy = get_method(f"policy:{path}")
    assert policy.traits.receding and policy.traffic == 2
    env = DrivingEnv("merging", receding=True, traffic=2)
    obs, _ = env.reset(seed=1)
    decision = policy.decide(env.perceived, np.random.default_rng())
    manual = np.tanh(obs.reshape(-1) @ network.weights[0].T + network.biases[0])
    expected = int(np.argmax(manual @ network.weights[1].T + network.biases[1]))
    assert decision.ev_action == expected


def test_a_policy_without_a_network_for_the_scenario_fails_in_one_line(tmp_path):
    rng = np.random.default_rng(1)
    path = tmp_path / "merge-only.npz"
    write(path, {"merging": _network(54, rng)}, 4, False, {})
    env = DrivingEnv("roundabout")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="no network for scenario 'roundabout'"):
        trained_policy(f"policy:{path}").decide(env.perceived, rng)


def _bad_files(tmp_path):
    rng = np.random.default_rng(2)
    text = tmp_path / "notes.txt"
    text.write_text("not a policy")
    wide = tmp_path / "wide.npz"
    write(wide, {"merging": _network(55, rng)}, 4, False, {})
    other = tmp_path / "other.npz"
    np.savez(other, weights=np.zeros(3))
    three = tmp_path / "three.npz"
    net = _network(54, rng)
    write(three, {"merging": Network(net.weights[:1] + (np.zeros((3, 8)),),
                                     net.biases[:1] + (np.zeros(3),), "tanh")}, 4,
          False, {})  # fmt: skip
    return [
        (tmp_path / "missing.npz", "cannot read"),
        (text, "cannot read"),
        (other, "is not a policy file"),
        (wide, "observation shape does not match: layer 0 takes (55,) inputs, "
         "expected 54"),
        (three, "has 3 outputs, expected 2"),
    ]  # fmt: skip


def test_an_unusable_policy_file_is_one_line(tmp_path):
    for path, match in _bad_files(tmp_path):
        with pytest.raises(MethodError, match=re.escape(match)) as error:
            get_method(f"policy:{path}")
        assert "\n" not in str(error.value)


def test_the_command_line_refuses_an_unusable_policy_file_with_exit_2(tmp_path, capsys):
    for path, match in _bad_files(tmp_path):
        argv = ["run", "--method", f"policy:{path}", "--episodes", "1"]
        argv += ["--out", str(tmp_path / "out")]
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: --method") and match in err
        assert err.count("\n") == 1
    assert not (tmp_path / "out").exists()
