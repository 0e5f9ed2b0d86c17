"""Where an episode's time goes: cProfile over a batch of episodes, in process.

    python benchmarks/profile_episode.py --scenario merging --episodes 100 --engine fast
    python benchmarks/profile_episode.py --method qg-g4 --protocol uncertain \
        --set protocol.decision=receding --set safety.surrogate=ttc   # an arm

prints the functions with the most time of their own (cProfile's tottime) and
the wall time per episode on the engine chosen (`--engine`, default the
config's `protocol.engine`), under a protocol preset (`--protocol`) with
run-config keys set (`--set section.key=value`, as a robustness arm sets
the loop and the safety layer); docs/performance.md keeps its output.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
import tomllib

from repro.config import (
    ENGINES,
    SCENARIOS,
    load_config,
    protocol_presets,
    with_engine,
    with_overrides,
)
from repro.engine.episode import run_episode
from repro.execution.tasks import episode_seed
from repro.schema import ConfigError


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", choices=SCENARIOS, default="merging")
    parser.add_argument("--method", default="cg-epd")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--engine", choices=ENGINES, default=None)
    parser.add_argument("--protocol", choices=sorted(protocol_presets()))
    parser.add_argument(
        "--set", action="append", default=[], metavar="SECTION.KEY=VALUE"
    )
    args = parser.parse_args()
    overrides = {
        key: _value(value) for key, _, value in (i.partition("=") for i in args.set)
    }
    try:
        config = with_overrides(load_config(None, args.protocol), overrides)
    except ConfigError as error:
        parser.error(f"--set: {error}")
    config = with_engine(config, args.engine)
    n = args.episodes

    def episodes(batch: int) -> None:
        """Batch `batch` of `n` episodes: each batch has seeds of its own, so
        that no unnecessary-yield replay is remembered from an earlier one."""
        for i in range(batch * n, (batch + 1) * n):
            run_episode(
                config, args.scenario, args.method, "uniform", episode_seed(0, i)
            )

    episodes(0)  # warm-up: imports and per-process caches stay out of the profile
    start = time.perf_counter()
    episodes(1)
    plain = time.perf_counter() - start
    profile = cProfile.Profile()
    profile.runcall(episodes, 2)
    print(
        f"{args.scenario}, {args.method}, {config.protocol.engine} engine, "
        f"protocol {args.protocol or 'default'}{f' {overrides}' if overrides else ''}, "
        f"{n} episodes: "
        f"{1000 * plain / n:.1f} ms per episode unprofiled"
    )
    pstats.Stats(profile).sort_stats("tottime").print_stats(args.top)


def _value(text: str):
    """A `--set` value as TOML reads it (4, 0.5, [0, 1]), else the text itself."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


if __name__ == "__main__":
    main()
