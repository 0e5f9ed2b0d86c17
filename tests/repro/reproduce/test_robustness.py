"""The robustness section: its factorial's arms and cells, and its ranking
tests and what QG-G4 adds, on synthetic rows."""

from __future__ import annotations

from synthetic import MEASURES

from repro import paper
from repro.engine.episode import EpisodeResult
from repro.metrics import CellResult
from repro.reproduce.cells import ARMS, Cell
from repro.reproduce.robustness import ADDED_HEAD, RobustnessRow, added, rankings
from repro.reproduce.table import result_row


def _row(arm, scenario, method, collisions, successes, n=400, equilibria=200):
    """A row whose first joint action is an equilibrium in `equilibria` episodes."""
    result = CellResult(
        scenario, method, "uniform", n, 0, collisions, successes,
        n - collisions - successes, collisions / n, (0.0, 1.0), successes / n,
        (0.0, 1.0), 10.0, collisions, 0, collisions / n, 0.0, *MEASURES,
    )  # fmt: skip
    section = "paper" if (scenario, method) in paper.RESULTS else "ablation"
    members = [_episode(scenario, method, i, i < equilibria) for i in range(n)]
    cell = Cell(scenario, method, "uniform", section)
    return RobustnessRow(arm, result_row(cell, result, members, None))


def _episode(scenario, method, i, on_equilibrium):
    """An error-free episode on s01 (an equilibrium) or s00."""
    return EpisodeResult(
        scenario, method, "uniform", i, i, 0, int(on_equilibrium),
        *([float("nan")] * 4), "", 1, "success", "", False, 10.0, 5.0,
        5.0, 1.0, False, float("inf"), 2.0, 0.0, 10.0, 0.0, 10.0, 0.0,
    )  # fmt: skip


def _statuses(rows):
    return {(p, s, r.quantity): r.status for p, s, r in rankings(rows)}


def test_a_clear_winner_is_reproduced_and_a_tie_is_not():
    rows = []
    for arm in ARMS:
        for scenario in paper.SCENARIO_METHODS:
            rows += [
                _row(arm, scenario, "qg-g4", 2, 390, equilibria=390),
                _row(arm, scenario, "mobil", 60, 300),
                _row(arm, scenario, "cg-epd", 100, 200),
            ]
    statuses = _statuses(rows)
    assert set(statuses.values()) == {"reproduced"}
    tied = [
        _row(r.arm, r.row.scenario, "qg-g4", 60, 300) if r.row.method == "qg-g4" else r
        for r in rows
    ]
    statuses = _statuses(tied)
    # a tie at the paper's own tiny CR margin (2.8 % vs 3.1 %) cannot be decided
    assert statuses[(ARMS[0], "merging", "CR")] == "underpowered"
    # with no paper margin the power is for 10 points, which 400 episodes have
    assert statuses[(ARMS[0], "merging", "SR")] == "not reproduced"


def test_reproduce_refuses_an_unknown_protocol_in_one_line(tmp_path, capsys):
    from repro import cli

    argv = ["reproduce", "--quick", "--protocol", "nope"]
    assert cli.main([*argv, "--results-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --protocol: unknown 'nope'") and err.count("\n") == 1
    assert not any(tmp_path.iterdir())


def test_a_presets_table_splits_cr_into_the_iv_and_traffic():
    from dataclasses import replace

    from repro.reproduce.robustness import CSV_FIELDS, HEAD, table_cells

    robust = _row(ARMS[0], "merging", "idm", 30, 300)
    row = replace(
        robust.row, iv_collisions=12, traffic_collisions=18,
        iv_collision_rate=0.03, traffic_collision_rate=0.045,
    )  # fmt: skip
    cells = dict(zip(HEAD, table_cells(row), strict=True))
    assert (cells["CR IV"], cells["CR traffic"]) == ("3.0%", "4.5%")
    assert {"iv_collision_rate", "traffic_collision_rate"} <= set(CSV_FIELDS)


def test_what_qg_g4_adds_is_read_per_arm_against_each_method():
    from statsmodels.stats.proportion import confint_proportions_2indep

    once, receding = ARMS[0], ARMS[2]
    assert (once.loop, receding.loop) == ("once", "receding")
    rows = [
        _row(once, "merging", "qg-g4", 4, 390),
        _row(once, "merging", "cg-epd", 100, 200),
        _row(once, "merging", "idm", 4, 390),
        _row(receding, "merging", "qg-g4", 100, 200),
        _row(receding, "merging", "cg-epd", 4, 390),
    ]
    table = {
        (r[0], r[1]): dict(zip(ADDED_HEAD, r, strict=True))
        for r in added(rankings(rows))
    }
    first = table[(once.label, "merging")]
    low, high = confint_proportions_2indep(4, 400, 100, 400, method="newcomb")
    assert first["vs cg-epd"] == f"-24.0 [{100 * low:+.1f}, {100 * high:+.1f}] lower"
    assert first["vs idm"].endswith(" ~") and first["vs mobil"] == "-"
    assert table[(receding.label, "merging")]["vs cg-epd"].endswith(" higher")
    assert set(table) == {(once.label, "merging"), (receding.label, "merging")}


def test_the_factorial_crosses_every_preset_loop_and_safety_layer():
    from repro.config import SCENARIOS, load_config
    from repro.reproduce.cells import (
        LOOPS,
        PRESETS,
        SAFETY_LAYERS,
        robustness_cells,
        robustness_methods,
        robustness_point,
        robustness_points,
    )

    assert {(a.preset, a.loop, a.safety) for a in ARMS} == {
        (p, loop, s) for p in PRESETS for loop in LOOPS for s in SAFETY_LAYERS
    }
    points = {p.name: p.config for p in robustness_points(None)}
    for arm in ARMS:
        preset = load_config(None, arm.preset)
        config = points[arm.point]
        assert (config.protocol.decision, config.safety.surrogate) == (
            arm.loop,
            arm.safety,
        )
        assert config.uncertainty == preset.uncertainty  # the rest is the preset's
        assert config.estimate == preset.estimate
    cells = robustness_cells(7, 3)
    for arm in ARMS:
        for scenario in SCENARIOS:
            methods = {
                c.method
                for c in cells
                if (c.point, c.scenario) == (arm.point, scenario)
            }
            expected = set(robustness_methods())
            if scenario not in paper.SCENARIO_METHODS:  # no network for it
                expected.discard("learned")
            assert methods == expected, (arm, scenario)
    calibrating = {c.point for c in cells if c.method.startswith("forced-")}
    assert calibrating == {robustness_point(p) for p in PRESETS}
    assert {c.episodes for c in cells if c.point in calibrating} == {3}


def test_a_forced_joint_action_plays_the_same_episode_in_either_loop():
    """Why each preset's calibration runs once for all its arms' loops."""
    from repro.config import load_config
    from repro.engine.episode import run_episode
    from repro.execution.tasks import episode_seed
    from repro.experiments.results import JOINT_ACTIONS
    from repro.methods.forced import forced_name
    from repro.reproduce.cells import LOOPS

    preset = load_config(None, "uncertain")
    for scenario in ("merging", "roundabout"):
        for j, k in JOINT_ACTIONS:
            for i in range(2):
                seed = episode_seed(0, i)
                ended = {
                    loop: run_episode(
                        arm_config(preset, loop),
                        scenario,
                        forced_name(j),
                        forced_name(k),
                        seed,
                    )  # fmt: skip
                    for loop in LOOPS
                }
                once, receding = (ended[loop] for loop in LOOPS)
                assert receding.n_decisions > once.n_decisions == 1
                assert (once.outcome, once.sim_time_s, once.headway_m) == (
                    receding.outcome,
                    receding.sim_time_s,
                    receding.headway_m,
                ), (scenario, j, k, i)


def arm_config(preset, loop):
    from repro.reproduce.cells import Arm

    return Arm("uncertain", loop, "off").config(preset)


def test_the_calibrated_preset_is_judged_on_the_rows_it_can_change_only():
    from repro.experiments.protocol_fit import z_score
    from repro.reproduce.robustness import FITTED_ARM, out_of_sample

    rows = [
        _row(FITTED_ARM, scenario, method, 12, 380)
        for scenario, methods in paper.SCENARIO_METHODS.items()
        for method in methods
    ]
    (text, blank) = out_of_sample(rows)
    assert blank == ""
    z_cr = z_score(12 / 400, 400, paper.RESULTS[("roundabout", "qg-g4")].collision_rate)
    z_sr = z_score(380 / 400, 400, paper.RESULTS[("roundabout", "qg-g4")].success_rate)
    assert f"qg-g4 CR 3.0% (paper 1.3%, z = {z_cr:+.2f})" in text
    assert f"qg-g4 SR 95.0% (paper 98.7%, z = {z_sr:+.2f})" in text
    assert "The other 6 roundabout rows (cor-mp, idm, cg-epd, cg-ms, qg-u1-1, " in text
    assert "z =" not in text.partition("In the roundabout")[0]  # merging: in sample
    assert out_of_sample([r for r in rows if r.row.method != "qg-g4"]) == []
