"""`ego.twin.twin` copies a scene as `copy.deepcopy` does, sharing what never
changes."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ego.twin import RandomStateCopy, twin
from repro.config import SCENARIOS, load_config
from repro.engine.fast import adopt
from repro.scenarios import get_scenario


def _scene(scenario: str, engine_fast: bool):
    world = get_scenario(scenario, load_config())
    initial = world.sample_initial(np.random.default_rng(4), 1.0)
    scene = world.build(initial, np.random.RandomState(4), 2)
    return adopt(scene) if engine_fast else scene


def _deep(scene):
    memo = {
        id(scene.road.network): scene.road.network,
        id(scene.scenario): scene.scenario,
    }
    return copy.deepcopy(scene, memo)


def _states(scene) -> list:
    return [
        (*v.position.tolist(), v.heading, v.speed, v.lane_index, v.crashed)
        for v in scene.road.vehicles
    ]


@pytest.mark.parametrize("engine_fast", [False, True])
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_a_twin_steps_as_a_deep_copy_does_and_leaves_the_original(
    scenario, engine_fast
):
    scene = _scene(scenario, engine_fast)
    before = _states(scene)
    copies = twin(scene), _deep(scene)
    for _ in range(45):
        for one in copies:
            one.road.act()
            one.road.step(1 / 15)
        assert _states(copies[0]) == _states(copies[1])
    assert _states(scene) == before
    ours = twin(scene)
    assert ours.road.network is scene.road.network
    assert ours.ev.lane is scene.ev.lane
    assert ours.ev is not scene.ev and ours.ev.position is not scene.ev.position
    assert ours.ev.behaviour is not scene.ev.behaviour


def test_the_copied_generator_draws_what_the_original_would_have():
    rng = np.random.RandomState(7)
    rng.standard_normal()  # a cached Gaussian is part of the state
    reference = copy.deepcopy(rng)
    lazy = twin_rng = RandomStateCopy(rng)
    rng.uniform(size=5)  # the original draws on: the copy keeps the old state
    assert lazy.uniform(size=3).tolist() == reference.uniform(size=3).tolist()
    assert twin_rng.standard_normal() == reference.standard_normal()
    assert copy.deepcopy(lazy).uniform() == copy.deepcopy(reference).uniform()


def test_a_twin_of_a_twin_draws_as_the_first_one_would():
    scene = _scene("merging", True)
    first = twin(scene)
    second = twin(first)
    expected = copy.deepcopy(scene.road.np_random).randint(1000, size=4)
    assert second.road.np_random.randint(1000, size=4).tolist() == expected.tolist()
    assert first.road.np_random.randint(1000, size=4).tolist() == expected.tolist()
