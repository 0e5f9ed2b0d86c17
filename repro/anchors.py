"""highway-env's own environments with their ego handed to highway-env's
`IDMVehicle`: the external anchor for the stock driver `idm-stock`.

`roundabout-v0` and `merge-v0` spawn their traffic their own way (highway-env's
`_make_vehicles`); replacing the controlled vehicle by `IDMVehicle.create_from`
keeps its position, speed and route, so the ego drives by IDM and MOBIL with
highway-env's parameters, exactly as `idm-stock` drives in this suite's scenes.
The episode runs at the protocol's simulation frequency and duration, and
counts a collision when the ego is crashed.

`python -m repro anchor` (`compare`) measures, in one run and on the same
seeds, the stock environment with its IDM ego beside `idm-stock` in the
suite's scenario under the `highway-env-traffic` preset (its vehicles placed
as the stock environment places them), each collision rate with its 95 %
Wilson interval, and says whether the intervals overlap.
"""

from __future__ import annotations

import argparse
import json
import warnings
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import highway_env  # noqa: F401  (registers roundabout-v0 and merge-v0)
from highway_env.vehicle.behavior import IDMVehicle

from repro.config import Protocol, RunConfig, load_config
from repro.engine.episode import run_episode
from repro.engine.iv_policies import IV_POLICIES
from repro.execution.tasks import episode_seed
from repro.metrics import wilson_interval

ANCHORS = {"roundabout": "roundabout-v0", "merging": "merge-v0"}
"""Scenario name -> highway-env's environment for the same situation."""
PRESET = "highway-env-traffic"  # the protocol that spawns as the stock envs do
METHOD = "idm-stock"


@dataclass(frozen=True)
class AnchorResult:
    """Collisions of the IDM ego in `episodes` seeded episodes of `env_id`."""

    env_id: str
    episodes: int
    collisions: int

    @property
    def collision_rate(self) -> float:
        return self.collisions / self.episodes


def idm_ego_env(env_id: str, seed: int, protocol: Protocol) -> gym.Env:
    """`env_id` after `reset(seed=seed)`, its controlled vehicle replaced by an
    `IDMVehicle` in the same state, at the protocol's frequencies and duration."""
    with warnings.catch_warnings():  # the -v0 ids are the anchors, though not newest
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(
            env_id,
            config={
                "simulation_frequency": protocol.simulation_frequency_hz,
                "policy_frequency": protocol.policy_frequency_hz,
                "duration": protocol.max_duration_s,
            },
        )
    env.reset(seed=seed)
    base = env.unwrapped
    ego = IDMVehicle.create_from(base.vehicle)
    vehicles = base.road.vehicles
    vehicles[vehicles.index(base.vehicle)] = ego
    base.vehicle = ego
    return env


def idm_ego_collides(env_id: str, seed: int, protocol: Protocol) -> bool:
    """Whether the IDM ego of `idm_ego_env` crashes before the episode ends."""
    env = idm_ego_env(env_id, seed, protocol)
    try:
        idle = env.unwrapped.action_type.actions_indexes["IDLE"]  # IDM ignores it
        terminated = truncated = False
        while not (terminated or truncated):
            _, _, terminated, truncated, _ = env.step(idle)
        return bool(env.unwrapped.vehicle.crashed)
    finally:
        env.close()


def anchor(env_id: str, seeds: Iterable[int], protocol: Protocol) -> AnchorResult:
    """The IDM ego's collisions over `seeds` (one episode each) of `env_id`."""
    outcomes = [idm_ego_collides(env_id, seed, protocol) for seed in seeds]
    return AnchorResult(env_id, len(outcomes), sum(outcomes))


@dataclass(frozen=True)
class Rate:
    """Collisions in `episodes` episodes of one arm, with its 95 % Wilson interval."""

    arm: str
    episodes: int
    collisions: int

    @property
    def rate(self) -> float:
        return self.collisions / self.episodes

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.collisions, self.episodes)

    def overlaps(self, other: Rate) -> bool:
        """Whether the two 95 % intervals share a point."""
        (a, b), (c, d) = self.interval, other.interval
        return a <= d and c <= b


def _stock_collides(task: tuple[str, int, Protocol]) -> bool:
    return idm_ego_collides(*task)


def _suite_collides(task: tuple[RunConfig, str, str, int]) -> bool:
    config, scenario, iv_policy, seed = task
    return run_episode(config, scenario, METHOD, iv_policy, seed).outcome == "collision"


def compare(
    scenario: str,
    episodes: int,
    root_seed: int,
    iv_policies: Iterable[str],
    config: RunConfig,
    workers: int = 1,
) -> list[Rate]:
    """The stock environment of `scenario` with an IDM ego, then `idm-stock`
    under `config` against each IV policy, on the seeds of episodes 0..n-1 of
    the root seed (`episode_seed`): one `Rate` per arm, in that order."""
    seeds = [episode_seed(root_seed, i) for i in range(episodes)]
    env_id = ANCHORS[scenario]
    arms = [
        (
            f"{env_id} IDM ego",
            _stock_collides,
            [(env_id, s, config.protocol) for s in seeds],
        )
    ]
    for iv in iv_policies:
        tasks = [(config, scenario, iv, s) for s in seeds]
        arms.append((f"{METHOD} {scenario} iv={iv}", _suite_collides, tasks))
    with ProcessPoolExecutor(workers) as pool:
        return [
            Rate(arm, episodes, sum(pool.map(run, tasks, chunksize=8)))
            for arm, run, tasks in arms
        ]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario", choices=sorted(ANCHORS), default="roundabout",
        help="the scenario and its stock environment (default: roundabout)",
    )  # fmt: skip
    parser.add_argument("--episodes", type=int, default=150, help="seeds per arm")
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    parser.add_argument(
        "--iv-policy", action="append", choices=list(IV_POLICIES),
        help="the suite's IV policy (repeatable; default: reactive and uniform)",
    )  # fmt: skip
    parser.add_argument(
        "--protocol", default=PRESET, help=f"protocol preset (default: {PRESET})"
    )
    parser.add_argument("--workers", type=int, default=1, help="processes")
    parser.add_argument("--out", type=Path, default=None, help="also write JSON here")


def check(args) -> RunConfig:
    """The arguments' mistakes as `ValueError` lines, before any work; the config."""
    for name in ("episodes", "workers"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name}: must be >= 1, got {getattr(args, name)}")
    if args.seed < 0:
        raise ValueError(f"--seed: must be >= 0, got {args.seed}")
    if args.out is not None and not args.out.parent.is_dir():
        raise ValueError(f"--out: no such directory {str(args.out.parent)!r}")
    return load_config(protocol=args.protocol)


def main(args, config: RunConfig) -> int:
    ivs = list(dict.fromkeys(args.iv_policy or ["reactive", "uniform"]))
    rates = compare(args.scenario, args.episodes, args.seed, ivs, config, args.workers)
    stock = rates[0]
    print(f"{'arm':34s} {'n':>5} {'coll':>5} {'CR':>6}  95% Wilson       overlap")
    for r in rates:
        low, high = r.interval
        overlap = "" if r is stock else ("yes" if r.overlaps(stock) else "no")
        print(
            f"{r.arm:34s} {r.episodes:5d} {r.collisions:5d} {r.rate:6.1%}  "
            f"[{low:5.1%}, {high:5.1%}]  {overlap}"
        )
    if args.out is not None:
        record = {
            "protocol": args.protocol,
            "seed": args.seed,
            "arms": [
                {**asdict(r), "rate": r.rate, "interval": r.interval,
                 "overlaps_stock": r.overlaps(stock)}
                for r in rates
            ],
        }  # fmt: skip
        args.out.write_text(json.dumps(record, indent=1) + "\n")
        print(f"wrote {args.out}")
    return 0
