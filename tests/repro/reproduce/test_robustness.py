"""The robustness section's ranking tests, on synthetic rows."""

from __future__ import annotations

from synthetic import MEASURES

from repro import paper
from repro.engine.episode import EpisodeResult
from repro.metrics import CellResult
from repro.reproduce.cells import PRESETS, Cell
from repro.reproduce.robustness import RobustnessRow, rankings
from repro.reproduce.table import result_row


def _row(preset, scenario, method, collisions, successes, n=400, equilibria=200):
    """A row whose first joint action is an equilibrium in `equilibria` episodes."""
    result = CellResult(
        scenario, method, "uniform", n, 0, collisions, successes,
        n - collisions - successes, collisions / n, (0.0, 1.0), successes / n,
        (0.0, 1.0), 10.0, collisions, 0, collisions / n, 0.0, *MEASURES,
    )  # fmt: skip
    section = "paper" if (scenario, method) in paper.RESULTS else "ablation"
    members = [_episode(scenario, method, i, i < equilibria) for i in range(n)]
    cell = Cell(scenario, method, "uniform", section)
    return RobustnessRow(preset, result_row(cell, result, members, None))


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
    for preset in PRESETS:
        for scenario in paper.SCENARIO_METHODS:
            rows += [
                _row(preset, scenario, "qg-g4", 2, 390, equilibria=390),
                _row(preset, scenario, "mobil", 60, 300),
                _row(preset, scenario, "cg-epd", 100, 200),
            ]
    statuses = _statuses(rows)
    assert set(statuses.values()) == {"reproduced"}
    tied = [
        _row(r.preset, r.row.scenario, "qg-g4", 60, 300)
        if r.row.method == "qg-g4"
        else r
        for r in rows
    ]
    statuses = _statuses(tied)
    # a tie at the paper's own tiny CR margin (2.8 % vs 3.1 %) cannot be decided
    assert statuses[(PRESETS[0], "merging", "CR")] == "underpowered"
    # with no paper margin the power is for 10 points, which 400 episodes have
    assert statuses[(PRESETS[0], "merging", "SR")] == "not reproduced"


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

    robust = _row("uncertain", "merging", "idm", 30, 300)
    row = replace(
        robust.row, iv_collisions=12, traffic_collisions=18,
        iv_collision_rate=0.03, traffic_collision_rate=0.045,
    )  # fmt: skip
    cells = dict(zip(HEAD, table_cells(row), strict=True))
    assert (cells["CR IV"], cells["CR traffic"]) == ("3.0%", "4.5%")
    assert {"iv_collision_rate", "traffic_collision_rate"} <= set(CSV_FIELDS)
