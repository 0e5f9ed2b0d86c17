"""Engine performance: episodes against stock `merge-v0`, and worker scaling.

Run with ``nox -s bench -- benchmarks/test_bench_engine.py``; the ratios are
printed at the end of the module. Nothing here asserts a timing.
"""

import gymnasium as gym
import highway_env  # noqa: F401  (registers merge-v0)
import pytest

from repro.chunks import episode_seed, grid
from repro.config import load_config
from repro.episode import run_episode
from repro.runner import run_tasks

CONFIG = load_config()
SEEDS = [episode_seed(0, i) for i in range(20)]
STATS: dict[str, float] = {}


def _summary() -> list[str]:
    lines = ["", "engine benchmark summary (medians)"]
    if {"ours_s_per_sim_s", "reference_s_per_sim_s"} <= STATS.keys():
        ratio = STATS["reference_s_per_sim_s"] / STATS["ours_s_per_sim_s"]
        lines.append(
            f"  wall s per simulated s: ours {STATS['ours_s_per_sim_s']:.4f}, "
            f"merge-v0 step() {STATS['reference_s_per_sim_s']:.4f}: {ratio:.1f}x"
        )
    for scenario in ("merging", "roundabout"):
        if f"episode_{scenario}" in STATS:
            lines.append(
                f"  {scenario}: {1 / STATS[f'episode_{scenario}']:.1f} episodes/s "
                "on one core (cg-epd, uniform IV)"
            )
    if {"workers_1", "workers_2"} <= STATS.keys():
        speedup = STATS["workers_1"] / STATS["workers_2"]
        lines.append(f"  runner, 2 workers vs 1: {speedup:.2f}x")
    return lines


@pytest.fixture(scope="module", autouse=True)
def report(print_summary):
    print_summary(_summary)


@pytest.mark.parametrize("scenario", ["merging", "roundabout"])
def test_episode(benchmark, scenario):
    rows = benchmark.pedantic(
        lambda: [run_episode(CONFIG, scenario, "cg-epd", "uniform", s) for s in SEEDS],
        rounds=3,
    )
    median = benchmark.stats.stats.median
    STATS[f"episode_{scenario}"] = median / len(SEEDS)
    if scenario == "merging":
        STATS["ours_s_per_sim_s"] = median / sum(r.sim_time_s for r in rows)


def test_reference_merge_v0(benchmark):
    """Stock merge-v0 through its public step(), for the same simulated time."""
    env = gym.make("merge-v0")
    seconds_per_step = 1.0 / env.unwrapped.config["policy_frequency"]
    steps = 40  # simulated seconds = steps * seconds_per_step

    def loop():
        env.reset(seed=0)
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(1)  # IDLE
            if terminated or truncated:
                env.reset(seed=0)

    benchmark.pedantic(loop, rounds=3)
    STATS["reference_s_per_sim_s"] = benchmark.stats.stats.median / (
        steps * seconds_per_step
    )
    env.close()


@pytest.mark.parametrize("workers", [1, 2])
def test_runner_scaling(benchmark, tmp_path_factory, workers):
    tasks = grid(["merging", "roundabout"], ["cg-epd"], ["uniform"], 400, 0)

    def run():
        run_tasks(tasks, CONFIG, tmp_path_factory.mktemp("run"), workers=workers)

    benchmark.pedantic(run, rounds=1)
    STATS[f"workers_{workers}"] = benchmark.stats.stats.median
