"""The learned policy in the robustness section: a method of its grid, out of
the paper's ranking tests, compared with QG-G4 and the baselines beside them."""

from __future__ import annotations

from test_robustness import _row

from repro import paper
from repro.methods import methods
from repro.reproduce.cells import ARMS, robustness_cells, robustness_methods
from repro.reproduce.learned import comparisons
from repro.reproduce.robustness import rankings


def _rows(learned_collisions: int):
    rows = []
    for arm in ARMS:
        for scenario in paper.SCENARIO_METHODS:
            rows += [
                _row(arm, scenario, "qg-g4", 20, 370, equilibria=390),
                _row(arm, scenario, "idm", 60, 300),
                _row(arm, scenario, "learned", learned_collisions, 390),
            ]
    return rows


def test_the_learned_policy_runs_in_every_arm_where_it_has_a_network():
    assert robustness_methods() == [*methods(), "learned"]
    cells = {(c.point, c.scenario, c.method) for c in robustness_cells(5, 5)}
    for arm in ARMS:
        for scenario in paper.SCENARIO_METHODS:
            assert (arm.point, scenario, "learned") in cells
        assert (arm.point, "intersection", "learned") not in cells


def test_a_learned_policy_does_not_move_the_paper_ranking_tests():
    """QG-G4's rankings are the same whether or not a learned policy beats it."""
    without = [r for r in _rows(0) if r.row.method != "learned"]
    with_winner = _rows(0)
    assert [
        (p, s, r.quantity, r.p_value, r.p_adjusted, r.status)
        for p, s, r in rankings(without)
    ] == [
        (p, s, r.quantity, r.p_value, r.p_adjusted, r.status)
        for p, s, r in rankings(with_winner)
    ]
    competitors = {
        c.competitor for _, _, r in rankings(with_winner) for c in r.comparisons
    }
    assert competitors == {"idm"}


def test_the_comparison_says_lower_higher_or_no_difference():
    found = comparisons(_rows(0), "qg-g4")
    assert {(c.arm, c.scenario) for c in found} == {
        (a, s) for a in ARMS for s in paper.SCENARIO_METHODS
    }
    first = next(c for c in found if c.preset == "uncertain")
    assert first.distribution == "in distribution"
    text = first.describe()
    head = "learned in merging, in distribution: CR 0.0%: vs qg-g4 5.0%"
    assert text.startswith(head)
    assert "vs idm 15.0% (-15.0" in text and "lower" in text
    other = next(c for c in found if c.preset == "paper-calibrated")
    assert other.distribution == "out of distribution (trained on uncertain)"
    assert "SR 97.5%: vs qg-g4 92.5% (+5.0" in other.describe()
    tie = comparisons(_rows(20), "qg-g4")[0].describe()
    assert "vs qg-g4 5.0% (+0.0 [" in tie and "points, ~)" in tie
