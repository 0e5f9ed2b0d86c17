"""The episode's measures beyond its outcome (repro.engine.measures): TTC and
PET on hand-made motions, and time to goal, progress, TTC, PET and the
unnecessary yield on simulated episodes of every scenario."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from repro.config import RunConfig, load_config
from repro.engine.episode import _go_is_safe, run_episode
from repro.engine.measures import (
    following_ttc_s,
    in_lane_of,
    occupancy_s,
    pet_s,
    ttc_s,
)
from repro.engine.safety import Safety
from repro.execution.tasks import episode_seed
from repro.methods.forced import forced_name
from repro.scenarios import SCENARIO_CLASSES, get_scenario
from repro.scenarios.base import CONFLICTS

CONFIG = RunConfig()
NAMES = list(SCENARIO_CLASSES)
SEEDS = [episode_seed(0, i) for i in range(6)]
CROSSING = (-4.5, 4.5)


def test_following_ttc_is_the_bumper_gap_over_the_closing_speed():
    rear, front = (0.0, 15.0, 5.0), (20.0, 10.0, 5.0)
    assert following_ttc_s(rear, front) == pytest.approx(15.0 / 5.0)
    assert following_ttc_s(front, rear) == 0.0  # "rear" ahead: bodies overlap
    assert following_ttc_s((0.0, 10.0, 5.0), (20.0, 12.0, 5.0)) == math.inf
    assert following_ttc_s((0.0, 20.0, 5.0), (4.0, 5.0, 5.0)) == 0.0


def test_occupancy_at_the_present_speed():
    assert occupancy_s((-20.0, 10.0, 5.0), CROSSING) == pytest.approx((1.55, 2.45))
    assert occupancy_s((0.0, 10.0, 5.0), CROSSING) == pytest.approx((0.0, 0.45))
    assert occupancy_s((5.0, 10.0, 5.0), CROSSING) is None  # it has left
    assert occupancy_s((-20.0, 0.0, 5.0), CROSSING) == (math.inf, math.inf)
    assert occupancy_s((0.0, 0.0, 5.0), CROSSING) == (0.0, math.inf)


def test_crossing_ttc_is_the_second_entry_while_the_first_is_inside():
    ev = (-20.0, 10.0, 5.0)  # in the area from 1.55 s to 2.45 s

    def ttc(iv, zone=CROSSING, ev=ev):
        return ttc_s("crossing", zone, ev, iv, one_lane=False)

    assert ttc((-15.0, 10.0, 5.0)) == pytest.approx(1.55)
    assert ttc((-30.0, 10.0, 5.0)) == math.inf
    assert ttc((5.0, 10.0, 5.0)) == math.inf  # the IV has left
    assert ttc((0.0, 0.0, 5.0), ev=(0.0, 0.0, 5.0)) == 0.0
    assert ttc((-15.0, 10.0, 5.0), zone=None) == math.inf
    assert ttc((math.inf, 10.0, 5.0)) == math.inf  # off the routes


def test_merging_ttc_follows_once_the_ev_is_in_the_ivs_lane():
    zone = (-2.5, 2.5)
    ev, iv_behind = (0.0, 10.0, 5.0), (-20.0, 15.0, 5.0)
    # in one lane: the IV follows the EV, 15 m bumper gap, closing at 5 m/s
    assert ttc_s("merging", zone, ev, iv_behind, one_lane=True) == pytest.approx(3.0)
    # beside it (another lane), or on a crossing: the EV leaves the area at
    # 0.25 s, before the IV enters it
    assert ttc_s("merging", zone, ev, iv_behind, one_lane=False) == math.inf
    assert ttc_s("crossing", zone, ev, iv_behind, one_lane=True) == math.inf
    # both still heading for the merge point: the IV enters at 0.95 s, the EV
    # leaves at 1.25 s
    heading = ttc_s("merging", zone, (-10.0, 10.0, 5.0), (-12.0, 10.0, 5.0), False)
    assert heading == pytest.approx(0.95)


def test_in_lane_of_reads_the_other_vehicles_lane():
    world = get_scenario("merging", CONFIG)
    scene = world.build(world.sample_initial(np.random.default_rng(0), 1.0), None)
    assert not in_lane_of(scene.ev, scene.iv)  # the EV on the ramp
    scene.ev.position = scene.iv.position + np.array([30.0, 1.5])
    assert in_lane_of(scene.ev, scene.iv)  # ahead, within half a lane width
    scene.ev.position = scene.iv.position + np.array([30.0, 2.5])
    assert not in_lane_of(scene.ev, scene.iv)


def _pet(ev_m, iv_m, ev_enters=None, zone=(-2.5, 2.5), speed=10.0):
    times = [0.1 * (k + 1) for k in range(len(ev_m))]
    ev = [(s, speed, 5.0) for s in ev_m]
    iv = [(s, speed, 5.0) for s in iv_m]
    enters = ev_enters or [True] * len(ev_m)
    return pet_s(zone, times, ev, iv, enters)


def test_pet_is_the_second_entry_after_the_first_exit():
    # the IV crosses 0 m from 0.1 s (enters at -2) to 0.6 s (past 3); the EV enters
    # at 1.0 s: PET 0.4 s
    iv_m = [-2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    ev_m = [-9.0, -8.0, -7.0, -6.0, -5.0, -4.0, -3.5, -3.0, -2.8, -2.0]
    assert _pet(ev_m, iv_m) == pytest.approx(1.0 - 0.6)
    # an EV that is not yet on the IV's path does not enter
    late = [False] * 9 + [True]
    assert _pet([0.0] * 10, iv_m, ev_enters=late) == pytest.approx(1.0 - 0.6)


def test_pet_extrapolates_a_second_vehicle_that_has_not_arrived():
    ev_m = [-2.0, 0.0, 3.0, 6.0]  # in at 0.1 s, out at 0.3 s
    iv_m = [-40.0, -39.0, -38.0, -37.0]  # at 10 m/s, 34.5 m short at 0.4 s
    assert _pet(ev_m, iv_m) == pytest.approx(0.4 + 34.5 / 10.0 - 0.3)
    assert math.isnan(_pet(ev_m, iv_m, speed=0.0))  # stopped: it never comes
    assert math.isnan(_pet([0.0] * 4, iv_m))  # the first never leaves
    assert math.isnan(_pet(ev_m, iv_m, zone=None))
    # an EV that passes the area without entering it (another lane) never comes
    passing = [-5.0, -1.0, 4.0, 8.0]
    assert math.isnan(_pet(passing, ev_m, ev_enters=[False] * 4))


def test_every_scenario_declares_how_the_paths_meet():
    for name in NAMES:
        world = get_scenario(name, CONFIG)
        assert world.conflict in CONFLICTS
        zone = world.conflict_zone_m(world.goal_m / 2)
        if zone is not None:
            assert zone[0] < zone[1] < world.goal_m
    merging = get_scenario("merging", CONFIG)
    assert merging.conflict_zone_m(math.nan) is None  # the EV still on the ramp
    assert merging.conflict_zone_m(240.0) == (237.5, 242.5)


def _rows(name, method, iv_policy="uniform"):
    return [
        run_episode(CONFIG, name, method, iv_policy, seed, i)
        for i, seed in enumerate(SEEDS)
    ]


@pytest.mark.parametrize("name", NAMES)
def test_time_to_goal_is_the_end_of_a_success_and_progress_reaches_the_goal(name):
    world = get_scenario(name, CONFIG)
    rows = _rows(name, "qg-g4-blind")
    assert {r.outcome for r in rows} >= {"success"}
    for row in rows:
        if row.outcome != "success":
            assert math.isnan(row.time_to_goal_s)
            continue
        assert row.time_to_goal_s == row.sim_time_s
        start = world.path_m(world.build(_initial(row), None).ev)
        end = start + row.progress_ratio * row.ev_v0_mps * row.sim_time_s
        step_m = (row.ev_v0_mps + 3.0) / CONFIG.protocol.simulation_frequency_hz
        assert world.goal_m <= end <= world.goal_m + step_m  # one step at most past


def _initial(row):
    from repro.scenarios import Initial

    return Initial(
        row.ev_start_m, row.ev_v0_mps, row.iv_start_m, row.iv_v0_mps,
        row.conflict_offset_m,
    )  # fmt: skip


@pytest.mark.parametrize("name", NAMES)
def test_going_into_an_accelerating_iv_is_ttc_and_pet_zero(name):
    rows = _rows(name, forced_name(0), forced_name(0))
    assert all(r.collided_with == "iv" for r in rows)
    assert {(r.min_ttc_s, r.pet_s) for r in rows} == {(0.0, 0.0)}
    assert all(r.progress_ratio > 0.9 for r in rows)


@pytest.mark.parametrize("name", NAMES)
def test_yielding_behind_an_accelerating_iv_is_slower_and_leaves_a_gap(name):
    go = _rows(name, forced_name(0), forced_name(1))  # s01: the EV goes first
    wait = _rows(name, forced_name(1), forced_name(0))  # s10: the IV goes first
    for first, second in zip(go, wait, strict=True):
        assert (first.outcome, second.outcome) == ("success", "success")
        assert second.time_to_goal_s > first.time_to_goal_s
        assert second.progress_ratio < first.progress_ratio
        assert second.pet_s > 0.0 and second.min_ttc_s > 0.0


def test_merging_ev_that_never_joins_the_main_lane_has_no_pet():
    for row in _rows("merging", forced_name(1), forced_name(1)):  # s11: deadlock
        assert row.outcome == "failure"
        assert math.isnan(row.pet_s) and row.min_ttc_s == math.inf


@pytest.mark.parametrize("name", NAMES)
def test_a_yield_is_unnecessary_exactly_when_the_same_episode_going_is_safe(name):
    for iv_action, unnecessary in ((0, False), (1, True)):
        rows = _rows(name, forced_name(1), forced_name(iv_action))
        assert {r.unnecessary_yield for r in rows} == {unnecessary}
    assert not any(r.unnecessary_yield for r in _rows(name, forced_name(0)))
    for row in _rows(name, "idm"):
        go = run_episode(CONFIG, name, forced_name(0), "uniform", row.seed)
        expected = row.ev_action == 1 and go.outcome != "collision"
        assert row.unnecessary_yield == expected


def test_the_replay_of_a_seed_runs_once_for_every_method_and_safety_layer():
    """Every method that yields on a seed shares that seed's forced-go replay,
    under either safety layer (the replay runs with it off); another preset
    runs its own. The shared answers are the ones each replay gives."""
    _go_is_safe.cache_clear()
    guarded = dataclasses.replace(CONFIG, safety=Safety(surrogate="ttc"))
    rows = [r for config in (CONFIG, guarded) for r in _rows_under(config)]
    yielded = {r.seed for r in rows if r.ev_action == 1}
    assert len(yielded) >= 2
    assert _go_is_safe.cache_info().misses == len(yielded)
    assert _go_is_safe.cache_info().hits == sum(r.ev_action == 1 for r in rows) - len(
        yielded
    )
    for row in rows:
        go = run_episode(CONFIG, "merging", forced_name(0), "uniform", row.seed)
        assert row.unnecessary_yield == (
            row.ev_action == 1 and go.outcome != "collision"
        )
    noisy = load_config(None, "uncertain")
    before = _go_is_safe.cache_info().misses
    _rows_under(noisy, methods=("cg-epd",))
    assert _go_is_safe.cache_info().misses > before


def _rows_under(config, methods=("idm", "cg-epd", "qg-g4-blind")):
    return [
        run_episode(config, "merging", method, "uniform", seed, i)
        for method in methods
        for i, seed in enumerate(SEEDS)
    ]
