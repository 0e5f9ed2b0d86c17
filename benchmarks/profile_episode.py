"""Where an episode's time goes: cProfile over a batch of episodes, in process.

    python benchmarks/profile_episode.py --scenario merging --episodes 100 --engine fast

prints the functions with the most time of their own (cProfile's tottime) and
the wall time per episode on the engine chosen (`--engine`, default the
config's `protocol.engine`); docs/performance.md keeps its output for both
engines.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from repro.config import ENGINES, SCENARIOS, load_config, with_engine
from repro.engine.episode import run_episode
from repro.execution.tasks import episode_seed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", choices=SCENARIOS, default="merging")
    parser.add_argument("--method", default="cg-epd")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--engine", choices=ENGINES, default=None)
    args = parser.parse_args()
    config = with_engine(load_config(), args.engine)
    seeds = [episode_seed(0, i) for i in range(args.episodes)]

    def episodes() -> None:
        for seed in seeds:
            run_episode(config, args.scenario, args.method, "uniform", seed)

    episodes()  # warm-up: imports and per-process caches stay out of the profile
    start = time.perf_counter()
    episodes()
    plain = time.perf_counter() - start
    profile = cProfile.Profile()
    profile.runcall(episodes)
    print(
        f"{args.scenario}, {args.method}, {config.protocol.engine} engine, "
        f"{args.episodes} episodes: "
        f"{1000 * plain / args.episodes:.1f} ms per episode unprofiled"
    )
    pstats.Stats(profile).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
