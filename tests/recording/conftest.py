"""Shared fixtures: recorded episodes and a reader built on rerun-sdk's RrdReader."""

from dataclasses import dataclass
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from repro import recording
from repro.config import RunConfig
from repro.episode import EpisodeResult, Trace, run_episode
from repro.methods import game_models, get_method
from repro.scenarios import SCENARIO_CLASSES

METHODS = tuple(game_models())


@dataclass
class Recorded:
    """One simulated episode, its trace and the path of its recording."""

    result: EpisodeResult
    trace: Trace
    path: Path


def simulate(config, scenario, method, iv_policy, seed, episode=0):
    """Run one episode with a `Trace`; return (result, trace)."""
    trace = Trace()
    result = run_episode(
        config, scenario, method, iv_policy, seed, episode, trace=trace
    )
    return result, trace


def record(root: Path, config, scenario, method, iv_policy, seed, episode=0):
    """Simulate and record one episode under `root` in the runner's layout."""
    result, trace = simulate(config, scenario, method, iv_policy, seed, episode)
    path = recording.record_episode(
        recording.episode_rrd_path(root, "test", result),
        result,
        trace,
        config,
        scenario,
        get_method(method).params(),
    )
    return Recorded(result, trace, path)


def read_rrd(path: Path) -> dict[tuple[str, bool], dict[str, list]]:
    """Every chunk's columns as Python lists, by (entity path, is static)."""
    store = RrdReader(path).stream().collect()
    out: dict[tuple[str, bool], dict[str, list]] = {}
    for chunk in store.stream():
        batch = chunk.to_record_batch()
        columns = out.setdefault((chunk.entity_path, chunk.is_static), {})
        for name, column in zip(batch.schema.names, batch.columns, strict=True):
            columns.setdefault(name, []).extend(column.to_pylist())
    return out


@pytest.fixture(scope="session")
def config() -> RunConfig:
    return RunConfig()


@pytest.fixture(scope="session")
def recorded(tmp_path_factory, config) -> list[Recorded]:
    """Every scenario under every game method (and two IV policies)."""
    root = tmp_path_factory.mktemp("rrd_out")
    cases = [
        (scenario, method, "uniform", 11 + i)
        for scenario in SCENARIO_CLASSES
        for i, method in enumerate(METHODS)
    ]
    cases += [("merging", "cg-ms", "reactive", 5), ("roundabout", "qg-g4", "mixed", 6)]
    return [record(root, config, *case, episode=i) for i, case in enumerate(cases)]
