import dataclasses
import warnings

import numpy as np
import pytest
from hypothesis import assume, given
from strategies import payoff_tables

from qgame import MERGING, ROUNDABOUT, Game, expected_payoffs, mixed_strategy, pure_nash


def test_merging_table_matches_paper_cells():
    # Paper table: (M,A) 0,0; (M,D) 10,4; (N,A) 4,10; (N,D) 1,1.
    cells = {(0, 0): (0, 0), (0, 1): (10, 4), (1, 0): (4, 10), (1, 1): (1, 1)}
    for (j, k), (ev, iv) in cells.items():
        assert MERGING.ev_payoffs[j][k] == ev and MERGING.iv_payoffs[j][k] == iv
    assert MERGING.ev_actions == ("Merge", "Not Merge")
    assert MERGING.iv_actions == ("Accelerate", "Decelerate")


def test_roundabout_table_matches_paper_cells():
    # Paper table: (A,A) 0,0; (A,I) 10,4; (D,A) 4,10; (D,I) 4,4.
    cells = {(0, 0): (0, 0), (0, 1): (10, 4), (1, 0): (4, 10), (1, 1): (4, 4)}
    for (j, k), (ev, iv) in cells.items():
        assert ROUNDABOUT.ev_payoffs[j][k] == ev and ROUNDABOUT.iv_payoffs[j][k] == iv
    assert ROUNDABOUT.ev_actions == ("Accelerate", "Decelerate")
    assert ROUNDABOUT.iv_actions == ("Accelerate", "Idle")


@pytest.mark.parametrize("game", [MERGING, ROUNDABOUT])
def test_pure_equilibria_are_s10_and_s01(game):
    assert pure_nash(game) == [(0, 1), (1, 0)]
    assert game.pure_nash() == [(0, 1), (1, 0)]


def test_mixed_strategy_merging_is_9_13():
    ms = mixed_strategy(MERGING)
    assert ms.ev_first == pytest.approx(9 / 13, abs=1e-15)
    assert ms.iv_first == pytest.approx(9 / 13, abs=1e-15)
    q = 9 / 13
    np.testing.assert_allclose(ms.joint(), np.outer([q, 1 - q], [q, 1 - q]))


def test_mixed_strategy_roundabout_is_3_5():
    ms = ROUNDABOUT.mixed_strategy()
    assert ms.ev_first == pytest.approx(0.6, abs=1e-15)
    assert ms.iv_first == pytest.approx(0.6, abs=1e-15)


def test_mixed_strategy_assigns_p_and_q_to_the_right_player():
    # Asymmetric game: EV payoffs alone fix p (the IV's probability).
    game = Game([[3, 0], [0, 1]], [[1, 0], [0, 2]])
    ms = mixed_strategy(game)
    assert ms.iv_first == pytest.approx(1 / 4)  # (1 - 0) / (3 - 0 - 0 + 1)
    assert ms.ev_first == pytest.approx(2 / 3)  # (2 - 0) / (1 - 0 - 0 + 2)


@given(payoff_tables, payoff_tables)
def test_mixed_strategy_makes_the_other_player_indifferent(a, b):
    game = Game(a, b)
    try:
        ms = mixed_strategy(game)
    except ValueError:
        return
    p, q = ms.iv_first, ms.ev_first
    np.testing.assert_allclose(a @ [p, 1 - p], (a @ [p, 1 - p])[0], atol=1e-9)
    np.testing.assert_allclose([q, 1 - q] @ b, ([q, 1 - q] @ b)[0], atol=1e-9)


@given(payoff_tables, payoff_tables)
def test_pure_nash_agrees_with_nashpy(a, b):
    nashpy = pytest.importorskip("nashpy")  # not in `nox -s tests-core`
    nash = nashpy.Game(a, b)
    eye = np.eye(2)
    expected = [
        (j, k)
        for j in range(2)
        for k in range(2)
        if all(nash.is_best_response(eye[j], eye[k]))
    ]
    assert pure_nash(Game(a, b)) == expected


@given(payoff_tables, payoff_tables)
def test_mixed_strategy_agrees_with_nashpy(a, b):
    nashpy = pytest.importorskip("nashpy")  # not in `nox -s tests-core`
    assume(len(set(a.ravel())) == 4 and len(set(b.ravel())) == 4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        eqs = list(nashpy.Game(a, b).support_enumeration())
    interior = [(r, c) for r, c in eqs if np.all(r > 1e-12) and np.all(c > 1e-12)]
    try:
        ms = mixed_strategy(Game(a, b))
    except ValueError:
        assert interior == []
        return
    assert len(interior) == 1
    r, c = interior[0]
    assert ms.ev_first == pytest.approx(r[0], abs=1e-9)
    assert ms.iv_first == pytest.approx(c[0], abs=1e-9)


def test_mixed_strategy_zero_denominator():
    with pytest.raises(ValueError, match="p is undefined"):
        mixed_strategy(Game([[1, 1], [1, 1]], [[0, 4], [10, 1]]))
    with pytest.raises(ValueError, match="q is undefined"):
        mixed_strategy(Game([[0, 10], [4, 1]], [[2, 2], [2, 2]]))


def test_mixed_strategy_outside_unit_interval():
    # Prisoner's dilemma: dominant strategies, no completely mixed equilibrium.
    with pytest.raises(ValueError, match=r"outside \[0, 1\]"):
        mixed_strategy(Game([[3, 0], [5, 1]], [[3, 5], [0, 1]]))


def test_expected_payoffs():
    np.testing.assert_allclose(
        expected_payoffs(MERGING, np.full((2, 2), 0.25)), [3.75, 3.75]
    )
    s01 = np.array([[0, 1], [0, 0]])
    np.testing.assert_allclose(MERGING.expected_payoffs(s01), [10, 4])
    batch = np.stack([s01, np.array([[0, 0], [1, 0]])])
    np.testing.assert_allclose(expected_payoffs(ROUNDABOUT, batch), [[10, 4], [4, 10]])


@pytest.mark.parametrize(
    ("probs", "match"),
    [
        (np.ones(4) / 4, "shape"),
        (np.full((2, 2), 0.3), "distribution"),
        (np.array([[1.5, -0.5], [0, 0]]), "distribution"),
        (np.array([[np.nan, 0], [0, 1]]), "finite"),
    ],
)
def test_expected_payoffs_bad_input(probs, match):
    with pytest.raises(ValueError, match=match):
        expected_payoffs(MERGING, probs)
    with pytest.raises(TypeError, match="game"):
        expected_payoffs("merging", np.full((2, 2), 0.25))


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (
            {"ev_payoffs": [[0, 1, 2], [3, 4, 5]]},
            ValueError,
            r"ev_payoffs must have shape \(2, 2\)",
        ),
        (
            {"iv_payoffs": [[0, np.inf], [1, 1]]},
            ValueError,
            "iv_payoffs must be finite",
        ),
        (
            {"ev_payoffs": [[0, np.nan], [1, 1]]},
            ValueError,
            "ev_payoffs must be finite",
        ),
        ({"iv_payoffs": [["a", "b"], ["c", "d"]]}, TypeError, "iv_payoffs"),
        ({"ev_actions": ("only one",)}, TypeError, "ev_actions"),
    ],
)
def test_game_validation(kwargs, exc, match):
    args = {"ev_payoffs": [[0, 10], [4, 1]], "iv_payoffs": [[0, 4], [10, 1]]} | kwargs
    with pytest.raises(exc, match=match):
        Game(**args)


def test_game_is_a_frozen_value():
    same = Game(
        np.array([[0, 10], [4, 1]]),
        [[0, 4], [10, 1]],
        ("Merge", "Not Merge"),
        ("Accelerate", "Decelerate"),
        "merging",
    )
    assert same == MERGING and hash(same) == hash(MERGING)
    with pytest.raises(dataclasses.FrozenInstanceError):
        MERGING.name = "x"
    with pytest.raises(ValueError):
        MERGING.table[0, 0, 0] = 1
