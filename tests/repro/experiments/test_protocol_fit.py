"""The misreading model and its fit (`repro.experiments.protocol_fit`): the knobs
are validated, misreadings happen at their rates and become collisions and
failures, only the rows that read the IV's reading can move, and the fit finds
known rates again."""

from __future__ import annotations

import math

import numpy as np
import pytest

from repro import paper
from repro.cli import main as cli
from repro.config import ConfigError, RunConfig, config_from_dict
from repro.engine.episode import run_episode
from repro.engine.estimate import Estimate
from repro.engine.uncertainty import Perception, Uncertainty
from repro.execution.tasks import episode_seed
from repro.experiments import protocol_fit
from repro.methods import get_method

DT = 1 / 15


@pytest.mark.parametrize("knob", ["misread_going_rate", "misread_yielding_rate"])
@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_a_misreading_rate_outside_0_1_is_refused_in_one_line(knob, value):
    with pytest.raises(ConfigError, match=rf"^uncertainty\.{knob}: ") as error:
        config_from_dict({"uncertainty": {knob: value}})
    assert "\n" not in str(error.value)


def test_a_bad_misreading_rate_exits_2_at_the_command_line(tmp_path, capsys):
    config = tmp_path / "bad.toml"
    config.write_text("[uncertainty]\nmisread_going_rate = 2.0\n")
    code = cli(
        ["run", "--config", str(config), "--scenario", "merging", "--method",
         "qg-g4", "--episodes", "1", "--out", str(tmp_path / "out"), "--rrd", "none"]
    )  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.count("\n") == 0
    assert "uncertainty.misread_going_rate: must be in [0, 1], got 2.0" in err


def test_readings_flip_at_their_own_rates():
    """50,000 readings of each kind: the flipped share is within 4 binomial
    standard errors of its rate (about 0.0018 and 0.0022 here), which a correct
    channel misses with probability below 1e-4; the seed is fixed."""
    u = Uncertainty(misread_going_rate=0.1, misread_yielding_rate=0.25)
    perception = Perception(u, np.random.default_rng(7), DT, Estimate())
    n = 50_000
    for reading, rate in ((True, 0.1), (False, 0.25)):
        flipped = sum(perception._misread(reading) != reading for _ in range(n))
        assert abs(flipped / n - rate) < 4 * math.sqrt(rate * (1 - rate) / n)


def test_no_misreading_draw_while_both_rates_are_off():
    perception = Perception(Uncertainty(), np.random.default_rng(7), DT, Estimate())
    before = perception.misread_rng.bit_generator.state
    assert perception._misread(True) is True and perception._misread(False) is False
    assert perception.misread_rng.bit_generator.state == before


def test_misreadings_become_collisions_and_failures_at_their_rates():
    """QG-G4 in merging under the paper protocol reads every IV right, so each
    misread going IV is a collision (s00) and each misread yielding one a
    failure (s11). 160 episodes: each kind's share among its IVs is within 4
    binomial standard errors (about 0.2 for n near 80) of its rate."""
    going, yielding = 0.3, 0.5
    config = config_from_dict({"uncertainty": protocol_fit.misreading(going, yielding)})
    rows = [
        run_episode(config, "merging", "qg-g4", "uniform", episode_seed(0, i), i)
        for i in range(160)
    ]
    for action, rate, outcome, gate in ((0, going, "collision", "Z"),
                                        (1, yielding, "failure", "I")):  # fmt: skip
        mine = [r for r in rows if r.iv_action == action]
        misread = [r for r in mine if r.iv_gate == gate]
        assert all(r.outcome == outcome for r in misread)
        assert all(r.outcome == "success" for r in mine if r not in misread)
        se = math.sqrt(rate * (1 - rate) / len(mine))
        assert abs(len(misread) / len(mine) - rate) < 4 * se


def test_only_the_methods_that_read_the_reading_can_move():
    assert protocol_fit.changeable_methods("merging") == ["qg-g4"]
    assert protocol_fit.changeable_methods("roundabout") == ["qg-g4"]
    on = config_from_dict({"uncertainty": protocol_fit.misreading(1.0, 1.0)})
    for scenario, methods in paper.SCENARIO_METHODS.items():
        for method in methods:
            pairs = [
                (repr(run_episode(RunConfig(), scenario, method, "uniform", s, i)),
                 repr(run_episode(on, scenario, method, "uniform", s, i)))
                for i, s in enumerate(episode_seed(0, i) for i in range(3))
            ]  # fmt: skip
            moved = any(off != turned for off, turned in pairs)
            assert moved == get_method(method).traits.reads_iv_reading, method


def test_the_fit_distance_is_zero_at_the_target_and_grows_away():
    row = protocol_fit.TARGET
    at = protocol_fit.z_distance(row.collision_rate, row.success_rate, 400)
    near = protocol_fit.z_distance(row.collision_rate + 0.01, row.success_rate, 400)
    far = protocol_fit.z_distance(
        row.collision_rate + 0.05, row.success_rate - 0.05, 400
    )
    assert at == 0.0 < near < far
    assert protocol_fit.z_score(0.3, 100, 0.2) > 0 > protocol_fit.z_score(0.1, 100, 0.2)


def test_the_fit_finds_known_rates_again(tmp_path):
    """Synthetic data: the rates simulated at known misreading rates (seed 0) as
    the target; the grid search on the same seed puts those rates first, at
    distance 0 (every other grid point runs other misreadings, so is farther)."""
    going, yielding, episodes = (0.0, 0.3), (0.0, 0.5), 30
    known = protocol_fit.search(
        episodes, 1, tmp_path / "known", going=(0.3,), yielding=(0.5,)
    )[0]
    target = paper.PaperRow(known["collision_rate"], known["success_rate"], None)
    assert target.collision_rate > 0 and target.success_rate < 1 - target.collision_rate
    rows = protocol_fit.search(
        episodes, 1, tmp_path / "a", going=going, yielding=yielding, target=target
    )
    best = rows[0]
    assert (best["misread_going_rate"], best["misread_yielding_rate"]) == (0.3, 0.5)
    assert best["z_distance"] == 0.0 < rows[1]["z_distance"]


@pytest.mark.parametrize("option", ["--episodes", "--test-episodes", "--workers"])
def test_the_fit_refuses_a_size_below_1_in_one_line(option, capsys):
    assert protocol_fit.main([option, "0"]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {option}: must be >= 1, got 0\n"
