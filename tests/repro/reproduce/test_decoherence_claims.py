"""The decoherence claims (repro.reproduce.claims.decoherence) on synthetic
cells: the threshold, Holm's part in it, the statuses, the registry, the
table reader and the report's section."""

from __future__ import annotations

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from synthetic import MEASURES, synthetic_rows

from repro import table as tables
from repro.engine.episode import EpisodeResult
from repro.methods.names import noisy
from repro.metrics import CellResult, wilson_interval
from repro.reproduce import claims
from repro.reproduce.claims import decoherence
from repro.reproduce.claims.common import Inputs
from repro.reproduce.claims.stats import ALPHA, Count, fisher_one_sided
from repro.reproduce.report import decoherence_section

PS = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0)


def result(scenario: str, method: str, collisions: int, n: int) -> CellResult:
    return CellResult(
        scenario, method, "uniform", n, 0, collisions, n - collisions, 0,
        collisions / n, wilson_interval(collisions, n),
        (n - collisions) / n, wilson_interval(n - collisions, n), 10.0,
        collisions, 0, collisions / n, 0.0, *MEASURES,
    )  # fmt: skip


def cells(
    target: dict[float, int],
    *,
    n: int = 1000,
    epd: int = 260,
    blind: int = 260,
    channel: str = "dephasing",
    protocol: str = "paper",
    scenario: str = "merging",
) -> list[decoherence.NoisyCell]:
    """QG-G4's collisions by p (p = 0: the noiseless qg-g4) beside the two
    noiseless comparison rows, as the sweep's cells."""
    names = {
        p: "qg-g4" if p == 0 else noisy("qg-g4", f"{channel}:{p:g}") for p in target
    }
    found = [result(scenario, names[p], k, n) for p, k in target.items()]
    found += [
        result(scenario, "cg-epd", epd, n),
        result(scenario, "qg-g4-blind", blind, n),
    ]
    return [decoherence.noisy_cell(protocol, r) for r in found]


def thresholds(found, channel="dephasing"):
    return {
        t.competitor: t
        for t in decoherence.thresholds(found, "paper", "merging", channel)
    }


def test_the_threshold_is_the_first_p_without_a_significant_advantage():
    found = cells({p: 0 if p < 0.5 else 260 for p in PS})
    result = thresholds(found)
    assert set(result) == set(decoherence.COMPETITORS)
    for t in result.values():
        assert t.p == 0.5
        assert [p for p, _ in t.tests] == list(PS)
        assert all(r.p_adjusted < ALPHA for p, r in t.tests if p < 0.5)
        assert t.failing.p_adjusted >= ALPHA
    (draft,) = decoherence.claims(Inputs((), {}, {}, noisy=tuple(found)))
    assert draft.status == "not reproduced"  # 1000 episodes: the tie is powered
    assert draft.numbers.count("no longer significantly below from p = 0.5") == 2
    assert draft.family == "decoherence, paper, merging, dephasing (16 tests)"
    assert {d.label for d in draft.differences} == {
        f"{noisy('qg-g4', 'dephasing:0.5')} - {name} collision_rate"
        for name in decoherence.COMPETITORS
    }


def test_an_advantage_at_every_p_has_no_threshold_and_is_reproduced():
    found = cells({p: 10 for p in PS})
    assert all(t.p is None for t in thresholds(found).values())
    (draft,) = decoherence.claims(Inputs((), {}, {}, noisy=tuple(found)))
    assert draft.status == "reproduced"
    assert draft.numbers.count("no such p in [0, 1]") == 2


def test_an_advantage_lost_only_at_p_1_is_reproduced():
    found = cells({p: 0 if p < 1 else 300 for p in PS})
    assert all(t.p == 1.0 for t in thresholds(found).values())
    (draft,) = decoherence.claims(Inputs((), {}, {}, noisy=tuple(found)))
    assert draft.status == "reproduced"


def test_holm_moves_the_threshold_below_the_raw_one():
    # at p = 0.5 a raw one-sided p between 0.01 and 0.05: significant alone,
    # not once adjusted with the 16 tests of the claim
    k = next(
        k
        for k in range(260, 0, -1)
        if 0.01 < fisher_one_sided(Count(k, 1000), Count(260, 1000), lower=True) < 0.05
    )
    found = cells({p: 0 if p < 0.5 else k if p == 0.5 else 260 for p in PS})
    for t in thresholds(found).values():
        assert t.failing.p_value < ALPHA <= t.failing.p_adjusted
        assert t.p == 0.5
    (draft,) = decoherence.claims(Inputs((), {}, {}, noisy=tuple(found)))
    assert draft.numbers.count("significant alone, not after Holm") == 2


def test_a_small_run_is_underpowered():
    found = cells({p: 0 if p < 0.5 else 12 for p in PS}, n=60, epd=15, blind=15)
    assert all(t.p == 0.5 for t in thresholds(found).values())
    (draft,) = decoherence.claims(Inputs((), {}, {}, noisy=tuple(found)))
    assert draft.status == "underpowered"
    assert draft.numbers.count("(underpowered)") == 2


def test_a_channel_without_its_comparison_rows_has_no_claim():
    found = [c for c in cells({p: 0 for p in PS}) if c.method != "qg-g4-blind"]
    assert decoherence.thresholds(found, "paper", "merging", "dephasing") == []
    assert decoherence.claims(Inputs((), {}, {}, noisy=tuple(found))) == []


def test_the_registry_numbers_one_claim_per_protocol_scenario_channel(tmp_path):
    found = []
    for protocol in ("paper", "uncertain"):
        for scenario in ("merging", "roundabout"):
            for channel in ("amplitude", "dephasing"):
                found += cells(
                    {p: 0 for p in PS}, protocol=protocol, scenario=scenario,
                    channel=channel,
                )  # fmt: skip
    found = list(dict.fromkeys(found))  # the noiseless cells, once per scenario
    rows = synthetic_rows()
    plain = claims.evaluate(rows)
    every = claims.evaluate(rows, noisy=found)
    assert every[: len(plain)] == plain
    beyond = every[len(plain) :]
    assert [c.id for c in beyond] == [f"D{i:02d}" for i in range(1, 9)]
    assert {c.kind for c in beyond} == {"beyond"}
    assert [c.claim.split(":")[0] for c in beyond[:3]] == [
        "paper, merging, dephasing",  # channels in qgame.noise.CHANNELS order
        "paper, merging, amplitude",
        "paper, roundabout, dephasing",
    ]
    assert claims.counts(every) == claims.counts(plain)
    claims.write_markdown(plain, tmp_path / "plain.md")
    claims.write_markdown(every, tmp_path / "every.md")
    assert "Beyond the paper" not in (tmp_path / "plain.md").read_text()
    text = (tmp_path / "every.md").read_text()
    assert text.count("| D0") == 8 and "Counts (beyond the paper): reproduced 8" in text


def test_read_cells_counts_the_sweep_table_per_protocol(tmp_path):
    assert decoherence.read_cells(tmp_path) == ()
    rows, protocols = [], []
    for protocol, collided in (("paper", (1, 0, 0)), ("uncertain", (1, 1, 0))):
        for method in ("cg-epd", noisy("qg-g4", "bitflip:0.2")):
            for episode, c in enumerate(collided):
                rows.append(episode_row(method, episode, c))
                protocols.append(protocol)
    table = tables.to_table(rows).append_column("protocol", pa.array(protocols))
    (tmp_path / decoherence.SWEEP).mkdir()
    pq.write_table(table, tmp_path / decoherence.SWEEP / "sweep.parquet")
    found = decoherence.read_cells(tmp_path)
    assert [
        (c.protocol, c.method, c.channel, c.p, c.result.collisions) for c in found
    ] == [
        ("paper", "cg-epd", "", 0.0, 1),
        ("paper", "qg-g4", "bitflip", 0.2, 1),
        ("uncertain", "cg-epd", "", 0.0, 2),
        ("uncertain", "qg-g4", "bitflip", 0.2, 2),
    ]
    assert {c.result.episodes for c in found} == {3}


def episode_row(method: str, episode: int, collided: int) -> EpisodeResult:
    return EpisodeResult(
        "merging", method, "uniform", episode, episode, 0, 0, 0.25, 0.25, 0.25,
        0.25, "", 1, "collision" if collided else "success", "iv" if collided else "",
        False, 10.0, 5.0, 5.0 if not collided else float("nan"), 1.0, False,
        float("inf"), float("nan"), 160.0, 15.0, 200.0, 16.0, 0.0,
    )  # fmt: skip


def test_the_report_tabulates_each_threshold():
    found = cells({p: 0 for p in PS}, channel="bitflip")
    found += cells({p: 0 if p < 0.3 else 260 for p in PS})
    html = "".join(decoherence_section(list(dict.fromkeys(found))))
    assert "Driving under decoherence" in html
    assert html.index("<td>dephasing</td>") < html.index("<td>bitflip</td>")
    assert (
        "<td>paper</td><td>merging</td><td>dephasing</td><td>0.3</td><td>0.3</td>"
        in html
    )
    assert "<td>bitflip</td><td>none in [0, 1]</td><td>none in [0, 1]</td>" in html


@pytest.mark.parametrize("channel", ["depolarizing", "amplitude@after"])
def test_the_channel_of_a_cell_is_read_off_its_name(channel):
    name, _, where = channel.partition("@")
    spec = f"{name}:0.3" + (f"@{where}" if where else "")
    (cell,) = [
        decoherence.noisy_cell("paper", result("merging", noisy("qg-g4", spec), 0, 10))
    ]
    assert (cell.method, cell.channel, cell.p) == ("qg-g4", channel, 0.3)


def test_the_sweeps_section_shows_the_thresholds_under_the_figure(tmp_path):
    import matplotlib.image

    from repro.reproduce.report import sweep_section

    directory = tmp_path / decoherence.SWEEP
    directory.mkdir()
    matplotlib.image.imsave(directory / "decoherence.png", [[0.0, 1.0], [1.0, 0.0]])
    assert "Driving under decoherence" not in "".join(sweep_section(tmp_path))
    methods = ["cg-epd", "qg-g4-blind", "qg-g4", noisy("qg-g4", "dephasing:1")]
    rows = [
        episode_row(method, episode, method in ("cg-epd", "qg-g4-blind"))
        for method in methods
        for episode in range(3)
    ]
    table = tables.to_table(rows).append_column("protocol", pa.array(["paper"] * 12))
    pq.write_table(table, directory / "sweep.parquet")
    html = "".join(sweep_section(tmp_path))
    assert html.index("alt='decoherence'") < html.index("Driving under decoherence")
    assert "<td>paper</td><td>merging</td><td>dephasing</td>" in html


def test_a_powered_tie_at_any_p_below_1_refutes_the_claim():
    # the first failing level (p = 0.3, 50 episodes) is underpowered, a later
    # one (p = 0.5, 1000 episodes, the competitors' rate) is a powered tie
    found = [
        decoherence.noisy_cell("paper", result("merging", c.result.method, 10, 50))
        if c.p == 0.3 and c.method == "qg-g4"
        else c
        for c in cells({p: 0 if p < 0.3 else 260 for p in PS})
    ]
    for t in thresholds(found).values():
        assert t.p == 0.3 and t.failing.status == "underpowered"
    (draft,) = decoherence.claims(Inputs((), {}, {}, noisy=tuple(found)))
    assert draft.status == "not reproduced"
