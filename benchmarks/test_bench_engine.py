"""Engine performance: the two engines against each other and against stock
`merge-v0`, worker scaling, and one worker pool shared by a command's runs.

Run with ``nox -s bench -- benchmarks/test_bench_engine.py``; the summary at the
end of the module gives, per scenario and engine (`protocol.engine`), episodes
per second on one core, the fast engine's ratio to the `highway-env` engine and
wall seconds per simulated second beside stock `merge-v0`, all measured in the
same alternating rounds (docs/performance.md). Nothing here asserts a timing.
"""

import contextlib
import os
import platform
import statistics
import sys
import time
import warnings

import gymnasium as gym
import highway_env  # noqa: F401  (registers merge-v0)
import pytest
from conftest import WARMUP, rounds, size

from repro.config import ENGINES, load_config, with_engine
from repro.engine.episode import _go_is_safe, run_episode
from repro.execution.runner import connected, execute_local, run_tasks
from repro.execution.tasks import episode_seed, grid
from repro.reproduce.cells import Arm

CONFIG = load_config()
CONFIGS = {engine: with_engine(CONFIG, engine) for engine in ENGINES}
SEEDS = [episode_seed(0, i) for i in range(size(20, 2))]
ARM = Arm("uncertain", "receding", "ttc")  # the robustness section's slowest arm
ARM_CONFIGS = {
    engine: with_engine(ARM.config(load_config(None, ARM.preset)), engine)
    for engine in ENGINES
}
SCENARIOS = ("merging", "roundabout", "intersection")
ROUNDS = rounds(5)
REFERENCE_STEPS = size(40, 4)  # merge-v0 policy steps per round
RUNNER_EPISODES = size(400, 10)  # per scenario
POOL_RUNS = size(6, 2)  # runs per batch: a reproduction's points, in small
POOL_EPISODES = size(80, 40)  # per run: 4 chunks (2 with BENCH_SMOKE), 2 workers
STATS: dict = {}


def _cpu() -> str:
    """The CPU's model name (Linux), or what `platform` knows of it."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _summary() -> list[str]:
    lines = [
        "",
        "engine benchmark summary (cg-epd, uniform IV, one core)",
        f"  command: {' '.join(sys.argv)}",
        f"  machine: {_cpu()}, {os.cpu_count()} cores, {platform.platform()}, "
        f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}",
    ]
    if "side_by_side" in STATS:
        lines.append(
            f"  side by side, medians of {ROUNDS} alternating rounds "
            f"({len(SEEDS)} episodes per scenario, {REFERENCE_STEPS} merge-v0 steps):"
        )
        rounds = STATS["side_by_side"]
        reference = statistics.median([r["merge-v0"] for r in rounds])
        lines.append(f"  merge-v0 step(): {reference:.4f} wall s per simulated s")
        for scenario in SCENARIOS:
            for engine in ENGINES:
                key = f"{scenario} {engine}"
                episodes_s = statistics.median([r[f"{key} episodes/s"] for r in rounds])
                per_sim_s = statistics.median([r[key] for r in rounds])
                ratio = statistics.median([r["merge-v0"] / r[key] for r in rounds])
                lines.append(
                    f"  {scenario}, {engine}: {episodes_s:.1f} episodes/s, "
                    f"{per_sim_s:.4f} wall s per simulated s, {ratio:.1f}x merge-v0"
                )
            fast = statistics.median(
                [r[f"{scenario} highway-env"] / r[f"{scenario} fast"] for r in rounds]
            )
            lines.append(f"  {scenario}: fast engine {fast:.2f}x highway-env engine")
    if "arm" in STATS:
        rounds = STATS["arm"]
        lines.append(f"  arm {ARM.label}, qg-g4, {len(SEEDS)} episodes per scenario:")
        for scenario in ARM_SCENARIOS:
            rates = {
                engine: statistics.median([r[f"{scenario} {engine}"] for r in rounds])
                for engine in ENGINES
            }
            ratio = statistics.median(
                [r[f"{scenario} highway-env"] / r[f"{scenario} fast"] for r in rounds]
            )
            lines.append(
                f"  {scenario}: highway-env {len(SEEDS) / rates['highway-env']:.1f}, "
                f"fast {len(SEEDS) / rates['fast']:.1f} episodes/s: "
                f"fast engine {ratio:.2f}x highway-env engine"
            )
    if "pool" in STATS:
        own, shared = (
            statistics.median(r[k] for r in STATS["pool"]) for k in ("own", "shared")
        )
        lines.append(
            f"  {POOL_RUNS} runs of {POOL_EPISODES} episodes on 2 workers: a pool "
            f"per run {own:.1f} s, one shared pool {shared:.1f} s ({own / shared:.2f}x)"
        )
    if {"workers_1", "workers_2"} <= STATS.keys():
        speedup = STATS["workers_1"] / STATS["workers_2"]
        lines.append(f"  runner, 2 workers vs 1: {speedup:.2f}x")
    return lines


@pytest.fixture(scope="module", autouse=True)
def report(print_summary):
    print_summary(_summary)


def _episodes(scenario: str, engine: str = "highway-env") -> float:
    """Simulated seconds of the benchmark's episodes of `scenario` on `engine`."""
    config = CONFIGS[engine]
    rows = [run_episode(config, scenario, "cg-epd", "uniform", s) for s in SEEDS]
    return sum(row.sim_time_s for row in rows)


@pytest.fixture(scope="module")
def merge_v0():
    with warnings.catch_warnings():  # the reference the ratios are measured against
        warnings.filterwarnings(
            "ignore", ".*merge-v0 is out of date", DeprecationWarning
        )
        env = gym.make("merge-v0")
    yield env
    env.close()


def _reference(env) -> float:
    """Stock merge-v0 through its public step(), IDLE; its simulated seconds."""
    env.reset(seed=0)
    for _ in range(REFERENCE_STEPS):
        _, _, terminated, truncated, _ = env.step(1)  # IDLE
        if terminated or truncated:
            env.reset(seed=0)
    return REFERENCE_STEPS / env.unwrapped.config["policy_frequency"]


def _timed(run) -> tuple[float, float]:
    """(wall seconds, simulated seconds) of one call of `run`."""
    start = time.perf_counter()
    simulated = run()
    return time.perf_counter() - start, simulated


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_episode(benchmark, scenario, engine):
    benchmark.pedantic(
        lambda: _episodes(scenario, engine), rounds=ROUNDS, warmup_rounds=WARMUP
    )


def test_reference_merge_v0(benchmark, merge_v0):
    benchmark.pedantic(
        lambda: _reference(merge_v0), rounds=ROUNDS, warmup_rounds=WARMUP
    )


def test_side_by_side(merge_v0):
    """Alternate both engines and merge-v0, round by round, so that all see the
    same machine load; keep each round's wall seconds per simulated second."""
    for engine in ENGINES:  # warm-up
        _episodes("merging", engine)
    _reference(merge_v0)
    rounds = []
    for _ in range(ROUNDS):
        found = {}
        for scenario in SCENARIOS:
            for engine in ENGINES:
                wall, simulated = _timed(lambda s=scenario, e=engine: _episodes(s, e))
                found[f"{scenario} {engine}"] = wall / simulated
                found[f"{scenario} {engine} episodes/s"] = len(SEEDS) / wall
        wall, simulated = _timed(lambda: _reference(merge_v0))
        found["merge-v0"] = wall / simulated
        rounds.append(found)
    STATS["side_by_side"] = rounds


ARM_SCENARIOS = ("merging", "roundabout")


def _arm_episodes(scenario: str, engine: str) -> None:
    """QG-G4's episodes in the arm, each unnecessary-yield replay run afresh."""
    _go_is_safe.cache_clear()
    for seed in SEEDS:
        run_episode(ARM_CONFIGS[engine], scenario, "qg-g4", "uniform", seed)


def test_arm_side_by_side():
    """Both engines, alternating, under the robustness section's slowest arm
    (perception noise, two traffic vehicles, a decision every second, the TTC
    layer): the traffic's models and the collision tests count here."""
    for engine in ENGINES:  # warm-up
        _arm_episodes("merging", engine)
    rounds = []
    for _ in range(ROUNDS):
        found = {}
        for scenario in ARM_SCENARIOS:
            for engine in ENGINES:
                start = time.perf_counter()
                _arm_episodes(scenario, engine)
                found[f"{scenario} {engine}"] = time.perf_counter() - start
        rounds.append(found)
    STATS["arm"] = rounds


def _pool_runs(shared: bool) -> float:
    """Wall seconds of `POOL_RUNS` runs on 2 workers, each with a pool of its
    own or all in one `connected` block (one pool)."""
    tasks = grid(["merging"], ["cg-epd"], ["uniform"], POOL_EPISODES, 0)
    start = time.perf_counter()
    with connected("local", 2, None) if shared else contextlib.nullcontext():
        for _ in range(POOL_RUNS):
            for _ in execute_local(tasks, CONFIG, 2, None):
                pass
    return time.perf_counter() - start


def test_shared_pool_side_by_side():
    """A pool per run against one pool for all, alternating: what spawning two
    workers (each importing highway-env and numba) costs a run."""
    STATS["pool"] = [
        {"own": _pool_runs(False), "shared": _pool_runs(True)} for _ in range(ROUNDS)
    ]


@pytest.mark.parametrize("workers", [1, 2])
def test_runner_scaling(benchmark, tmp_path_factory, workers):
    tasks = grid(["merging", "roundabout"], ["cg-epd"], ["uniform"], RUNNER_EPISODES, 0)

    def run():
        run_tasks(tasks, CONFIG, tmp_path_factory.mktemp("run"), workers=workers)

    benchmark.pedantic(run, rounds=1)
    STATS[f"workers_{workers}"] = benchmark.stats.stats.median
