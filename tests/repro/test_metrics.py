"""Wilson and Student-t intervals and the per-cell summary."""

import math

import pytest

from repro.engine.episode import EpisodeResult
from repro.metrics import Z_95 as Z
from repro.metrics import summarize, t_interval, wilson_interval


def test_wilson_known_value():
    # Wilson (1927) score interval for 5/10 at 95 %: 0.2366 .. 0.7634
    low, high = wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.23659, 0.76341), abs=1e-5)


def test_wilson_ends_are_exact_at_zero_and_all():
    assert wilson_interval(0, 1000)[0] == 0.0
    assert wilson_interval(1000, 1000)[1] == 1.0
    low, high = wilson_interval(0, 1000)
    assert high == pytest.approx(Z * Z / (1000 + Z * Z))  # upper end at k = 0


def test_wilson_contains_the_estimate_and_shrinks_with_n():
    for k, n in [(1, 3), (30, 100), (300, 1000)]:
        low, high = wilson_interval(k, n)
        assert low < k / n < high
    assert wilson_interval(300, 1000)[1] - wilson_interval(300, 1000)[0] < (
        wilson_interval(30, 100)[1] - wilson_interval(30, 100)[0]
    )


def test_wilson_without_trials_is_undefined():
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


# Values of the closed-form Wilson interval (centre ± half-width over 1 + z²/n)
# that this module computed before it called statsmodels; they must not move.
CLOSED_FORM = [
    ((1, 1), (0.20654931437723745, 1.0)),
    ((1, 3), (0.06149194472039621, 0.7923403991979522)),
    ((5, 10), (0.236593090512564, 0.7634069094874361)),
    ((6, 20), (0.1454772448676043, 0.5189728183535235)),
    ((1, 50), (0.003539259271646236, 0.10495443589637815)),
    ((25, 50), (0.3664451431682858, 0.6335548568317142)),
    ((49, 50), (0.8950455641036219, 0.9964607407283539)),
    ((33, 100), (0.24563122734128034, 0.4269465620490947)),
    ((1, 1000), (0.00017654637062607809, 0.0056425585979579355)),
    ((500, 1000), (0.4690696003681042, 0.5309303996318958)),
    ((999, 1000), (0.9943574414020421, 0.9998234536293739)),
    ((4115, 12345), (0.3250706599780572, 0.34169969951500423)),
]


@pytest.mark.parametrize(("counts", "expected"), CLOSED_FORM)
def test_wilson_equals_the_closed_form_values(counts, expected):
    low, high = wilson_interval(*counts)
    assert abs(low - expected[0]) <= 1e-12
    assert abs(high - expected[1]) <= 1e-12


def test_wilson_at_another_quantile_equals_the_closed_form():
    k, n, z = 3, 10, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    low, high = wilson_interval(k, n, z)
    assert abs(low - (centre - half)) <= 1e-12
    assert abs(high - (centre + half)) <= 1e-12


def test_a_missing_statistics_library_is_found_before_work_in_one_line(monkeypatch):
    import importlib.util

    from repro import extras

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "scipy" else real(name, *a),
    )
    extras.require("sim")  # scipy belongs to 'analysis'
    with pytest.raises(ModuleNotFoundError) as error:
        extras.require("sim", "analysis")
    hint = extras.install_hint(error.value)
    assert hint.startswith("scipy is not installed") and "'.[analysis]'" in hint
    assert "\n" not in hint
    assert extras.EXTRAS["statsmodels"] == "sim"


def test_the_summary_splits_collisions_by_what_was_hit():
    from repro.engine.episode import EpisodeResult
    from repro.metrics import summarize

    def row(i, outcome, collided_with, error=""):
        return EpisodeResult(
            "intersection", "idm", "uniform", i, i, 1, 0, *([math.nan] * 4), "", 1,
            outcome, collided_with, False, 10.0, 5.0, math.nan, 0.5, False,
            math.inf, math.nan, 0.0, 10.0, 0.0, 10.0, 0.0, error,
        )  # fmt: skip

    hits = ["iv", "traffic", "traffic", "obstacle", ""]
    rows = [row(i, "collision" if c else "success", c) for i, c in enumerate(hits)]
    rows.append(row(5, "collision", "traffic", error="boom"))  # errors not counted
    (cell,) = summarize(rows)
    assert (cell.collisions, cell.iv_collisions, cell.traffic_collisions) == (4, 1, 2)
    assert cell.iv_collision_rate == 1 / 5 and cell.traffic_collision_rate == 2 / 5
    record = cell.to_dict()
    assert record["iv_collisions"] == 1 and record["traffic_collision_rate"] == 0.4


def _episode(i, outcome, time_to_goal_s, unnecessary, min_ttc_s, pet_s, error=""):
    nan = float("nan")
    return EpisodeResult(
        "merging", "m", "uniform", i, i, 1, 1, nan, nan, nan, nan, "", 1, outcome,
        "", False, 10.0, 12.0, time_to_goal_s, 0.5 + 0.1 * i, unnecessary,
        min_ttc_s, pet_s, 160.0, 15.0, 100.0, 16.0, 0.0, error,
    )  # fmt: skip


def test_the_cell_summarises_efficiency_and_surrogate_safety():
    from scipy import stats

    nan, inf = float("nan"), float("inf")
    rows = [
        _episode(0, "success", 10.0, True, inf, 2.0),
        _episode(1, "success", 12.0, False, 2.0, 1.0),
        _episode(2, "failure", 15.0, False, 3.0, nan),  # reached, with a violation
        _episode(3, "collision", nan, False, 0.0, 0.0),
        _episode(4, "error", nan, True, nan, nan, error="boom"),
    ]
    (cell,) = summarize(rows)
    assert cell.episodes == 4 and cell.errors == 1
    assert cell.mean_time_to_goal_s == 11.0  # the successes only
    expected = stats.t.interval(0.95, 1, loc=11.0, scale=math.sqrt(2.0) / math.sqrt(2))
    assert cell.mean_time_to_goal_s_ci == pytest.approx(expected)
    assert cell.mean_progress_ratio == pytest.approx(0.65)
    assert (cell.unnecessary_yields, cell.unnecessary_yield_rate) == (1, 0.25)
    assert cell.unnecessary_yield_rate_ci == wilson_interval(1, 4)
    assert cell.median_min_ttc_s == 2.5  # inf counts: never on a collision course
    assert cell.median_pet_s == 1.0  # over the episodes with a PET


def test_the_time_interval_needs_two_successes_and_spread():
    assert all(math.isnan(v) for v in t_interval([3.0]))
    assert t_interval([3.0, 3.0]) == (3.0, 3.0)
