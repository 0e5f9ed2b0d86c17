"""End to end: `python -m repro reproduce` at a tiny size into a temporary directory.

Checks that every output the reproduction promises exists and parses, that a
second invocation resumes (no new episodes, identical table), and that a run
directory is not reused with another seed (`repro.rundir`).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import shutil
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.image
import pyarrow.parquet as pq
import pytest
from rerun.chunk import RrdReader

from repro import cli, paper
from repro.config import SCENARIOS
from repro.methods import methods
from repro.reproduce import all_cells, beyond_cells
from repro.reproduce.cells import ARMS, PRESETS, beyond_scenarios, robustness_methods
from repro.reproduce.claims import STATUSES
from repro.reproduce.report import sweep_section
from repro.sweeps import shipped_sweeps

EPISODES = 3
CALIBRATION_EPISODES = 2
ROBUSTNESS_EPISODES = 2
FIGURES = (
    "fig_state_probabilities",
    "fig_u1_expected_payoff",
    "fig_gate_pairs",
    "fig_calibration",
    "fig_rates",
    "fig_safety_efficiency",
    "fig_robustness",
    *(f"fig_safety_efficiency_{arm.slug}" for arm in ARMS),
    "fig_calibration_uncertain",
    "fig_calibration_paper-calibrated",
    "fig_aggregates",
)
REQUIRED_CLAIMS = ("C01", "C02", "C03", "C04a", "C04b", "C05", "C07", "C13")
REQUIRED_CLAIMS += ("C12a", "C12b", "C14a", "C14b", "C15a", "C15b", "C16a", "C16b")
REQUIRED_CLAIMS += ("C20", "C21", "C22b", "C23b", "C24a", "C24b")


def _argv(tmp: Path, seed: int = 0) -> list[str]:
    return [
        "reproduce",
        "--quick",
        "--episodes",
        str(EPISODES),
        "--calibration-episodes",
        str(CALIBRATION_EPISODES),
        "--seed",
        str(seed),
        "--results-dir",
        str(tmp / "results"),
        "--rrd-dir",
        str(tmp / "rrd_out"),
        "--workers",
        "2",
        "--sweeps-dir",
        str(tmp / "sweeps_out"),
        "--robustness-episodes",
        str(ROBUSTNESS_EPISODES),
    ]


def _episodes_in_all() -> int:
    """Every episode of the tiny reproduction: the grid, the calibration and
    the robustness section (each arm's cells, each preset's calibration)."""
    cells = len(all_cells()) * EPISODES
    calibration = 4 * len(SCENARIOS) * CALIBRATION_EPISODES
    methods = len(robustness_methods())
    arms = len(SCENARIOS) * methods - len(beyond_scenarios())  # learned: no network
    calibrated = len(PRESETS) * len(SCENARIOS) * 4 * CALIBRATION_EPISODES
    return cells + calibration + len(ARMS) * arms * ROBUSTNESS_EPISODES + calibrated


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reproduce")
    console = io.StringIO()
    with contextlib.redirect_stdout(console):
        assert cli.main(_argv(tmp)) == 0
    (tmp / "console.txt").write_text(console.getvalue())
    return tmp, tmp / "results" / "quick", tmp / "rrd_out" / "quick"


def test_the_console_counts_every_episode_and_names_the_recordings(quick):
    tmp, _, rrd = quick
    console = (tmp / "console.txt").read_text()
    total = _episodes_in_all()
    assert f" cells, {total} episodes (" in console.splitlines()[0]
    assert f" s for {total} episodes ({total} run by this invocation)" in console
    assert f"rrd:      {rrd}/ ({len(all_cells()) * EPISODES} episodes in " in console


def test_table_csv_has_every_cell_with_numbers(quick):
    _, out, _ = quick
    with (out / "table.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == len(all_cells())
    for row in rows:
        assert int(row["episodes"]) == EPISODES
        for name in ("collision_rate", "success_rate"):
            for key in (name, f"{name}_low", f"{name}_high"):
                assert 0.0 <= float(row[key]) <= 1.0
        low, cr, high = (
            float(row[k])
            for k in ("collision_rate_low", "collision_rate", "collision_rate_high")
        )
        assert low - 1e-12 <= cr <= high + 1e-12  # Wilson bounds carry rounding
        assert 0.0 <= float(row["unnecessary_yield_rate"]) <= 1.0
        assert float(row["mean_progress_ratio"]) > 0.0
        low, mean, high = (float(row[k]) for k in (
            "mean_time_to_goal_s_low", "mean_time_to_goal_s", "mean_time_to_goal_s_high"
        ))  # fmt: skip
        assert math.isnan(mean) or 0.0 < mean <= 20.0
        assert not low <= high or low <= mean <= high  # NaN below two successes
        if row["source"] == "paper":
            ref = paper.RESULTS[(row["scenario"], row["method"])]
            assert float(row["paper_collision_rate"]) == ref.collision_rate
            assert row["collision_rate_flag"] in ("True", "False")
        else:
            assert row["paper_collision_rate"] == ""


def test_table_md_lists_every_row(quick):
    _, out, _ = quick
    text = (out / "table.md").read_text()
    lines = [line for line in text.splitlines() if line.startswith("| ")]
    sections = 2 if beyond_cells() else 1
    assert len(lines) == sections + len(all_cells())
    assert "cg-ms (IV mixed)" in text and "ours (ablation)" in text


def test_figures_are_pngs(quick):
    _, out, _ = quick
    for name in FIGURES:
        image = matplotlib.image.imread(out / "figures" / f"{name}.png")
        assert image.ndim == 3 and image.shape[0] > 100


def test_claims_cover_the_required_ones(quick):
    _, out, _ = quick
    claims = json.loads((out / "claims.json").read_text())
    ids = {c["id"] for c in claims}
    assert set(REQUIRED_CLAIMS) <= ids
    assert all(c["status"] in STATUSES for c in claims)
    assert all(c["numbers"] and c["evidence"] and c["test"] for c in claims)
    text = (out / "claims.md").read_text()
    assert all(f"| {cid} |" in text for cid in ids)
    # three episodes per cell decide nothing that rests on a missing difference
    assert text.splitlines()[0].startswith("**Underpowered:")
    assert any(c["status"] == "underpowered" for c in claims)
    assert "Underpowered:" in (out / "report.html").read_text()


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images: list[str] = []
        self.tables = 0

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        self.tables += tag == "table"


def test_report_is_self_contained(quick):
    _, out, _ = quick
    parser = _Collector()
    parser.feed((out / "report.html").read_text())
    assert parser.tables >= 3
    assert "<h2>Safety and efficiency</h2>" in (out / "report.html").read_text()
    assert len(parser.images) == len(FIGURES)
    assert all(src.startswith("data:image/png;base64,") for src in parser.images)
    assert (
        "not run yet: <code>python -m repro sweep --config gate-pairs"
        in (out / "report.html").read_text()
    )


def _section(page: str, heading: str) -> str:
    start = page.index(f"<h2>{heading}")
    end = page.find("<h2>", start + 1)
    return page[start : end if end > 0 else len(page)]


def test_the_report_renders_its_sections_as_tables_and_notes_only_what_is_there(
    quick,
):
    """No section is raw Markdown in a <pre>: the robustness section is HTML
    tables; the red note stands under the paper's table only, not under
    "Beyond the paper", which has no paper values."""
    _, out, _ = quick
    page = (out / "report.html").read_text()
    assert "<pre" not in page and "|---|" not in page
    robustness = _section(page, "Robustness under uncertainty")
    assert robustness.count("<table>") == len(ARMS) + 1  # and what QG-G4 adds
    note = "Red: the paper's value lies outside"
    assert note in _section(page, "Results table")
    assert note not in _section(page, "Beyond the paper")


def test_report_embeds_a_finished_sweep_figure(tmp_path):
    figure = tmp_path / "gate-pairs" / "gate-pairs.png"
    figure.parent.mkdir()
    matplotlib.image.imsave(figure, [[0.0, 1.0], [1.0, 0.0]])
    html_text = "\n".join(sweep_section(tmp_path))
    parser = _Collector()
    parser.feed(html_text)
    assert len(parser.images) == 1 and parser.images[0].startswith("data:image/png")
    assert html_text.count("not run yet") == len(shipped_sweeps()) - 1


def test_manifest_has_what_a_rerun_needs(quick):
    _, out, _ = quick
    invocations = json.loads((out / "manifest.json").read_text())["invocations"]
    manifest = invocations[0]["reproduce"]  # the first invocation's own record
    for name in ("python", "numpy", "highway-env", "gymnasium", "rerun-sdk", "scipy"):
        assert manifest["versions"][name]
    assert manifest["root_seed"] == 0
    assert manifest["config"]["protocol"]["decision"]
    assert manifest["machine"]["cpu_count"] >= 1
    assert manifest["started"] <= manifest["ended"]
    assert manifest["episodes"] == _episodes_in_all()
    assert manifest["episodes_run"] == manifest["episodes"]  # a fresh run
    assert manifest["timings"]["qg-g4_decision_us"] > 0
    points = invocations[0]["point_wall_time_s"]  # one per point (keys sorted)
    assert "episodes" in points and len(points) == 1 + len(PRESETS) + len(ARMS)
    sections = manifest["sections_s"]
    assert set(sections) == {
        "paper grid and calibration",
        *(f"robustness, {preset}" for preset in PRESETS),
        "tables, figures and report",
    }
    assert sections["paper grid and calibration"] == points["episodes"] > 0
    for preset in PRESETS:
        arms = [s for p, s in points.items() if p.startswith(f"robustness/{preset}")]
        assert sections[f"robustness, {preset}"] == pytest.approx(sum(arms), abs=0.1)
    assert sections["tables, figures and report"] > 0


def test_one_rrd_per_cell_with_its_episodes_and_a_run_rrd(quick):
    _, out, rrd = quick
    files = [p for p in rrd.rglob("*.rrd") if p.name != "run.rrd"]
    assert len(files) == len(all_cells())
    assert {len(RrdReader(p).recordings()) for p in files} == {EPISODES}
    store = RrdReader(rrd / "run.rrd").stream().collect()
    assert sum(1 for _ in store.stream()) > 0
    manifest = json.loads((out / "manifest.json").read_text())
    entry = manifest["invocations"][0]["reproduce"]["rrd"]
    assert entry["recordings"] == len(all_cells()) * EPISODES
    assert entry["files"] == len(files) and entry["layout"] == "cell"


def test_rerun_resumes_and_reproduces_the_table(quick, capsys):
    """Run a copy again with nothing left to run, and with --rrd none: the
    console says no episode ran and names no recordings directory."""
    tmp, out, rrd = quick
    again = tmp / "again"
    shutil.copytree(out, again / "results" / "quick")
    argv = [*_argv(tmp), "--results-dir", str(again / "results"), "--rrd", "none"]
    assert cli.main(argv) == 0
    assert (again / "results" / "quick" / "table.csv").read_text() == (
        out / "table.csv"
    ).read_text()
    console = capsys.readouterr().out
    assert "results:" in console
    assert f" s for {_episodes_in_all()} episodes (0 run by this invocation)" in console
    assert "rrd:      none written (--rrd none)" in console
    assert str(rrd.parent) not in console


def test_another_seed_in_the_same_run_directory_is_refused(quick, capsys):
    tmp, _, _ = quick
    assert cli.main(_argv(tmp, seed=5)) == 2
    assert "--seed: " in capsys.readouterr().err


def test_robustness_covers_every_method_in_every_arm(quick):
    _, out, _ = quick
    with (out / "robustness.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    cells = {
        (r["preset"], r["loop"], r["safety"], r["scenario"], r["method"]) for r in rows
    }
    expected = {
        (a.preset, a.loop, a.safety, s, m)
        for a in ARMS
        for s in SCENARIOS
        for m in robustness_methods()
        if m != "learned" or s in paper.SCENARIO_METHODS
    }
    assert cells == expected and "learned" in robustness_methods()
    assert all(int(r["episodes"]) == ROBUSTNESS_EPISODES for r in rows)
    text = (out / "robustness.md").read_text()
    assert all(f"## Preset `{p}`" in text for p in PRESETS)
    assert "## What QG-G4 adds" in text
    assert all(f"| {a.label} | intersection | " in text for a in ARMS)
    assert text.count("### Loop `receding`, safety layer `ttc`") == len(PRESETS)
    assert "one-sided Fisher exact" in text
    assert "- learned in merging, in distribution: CR " in text
    assert "- learned in roundabout, out of distribution (trained on uncertain)" in text
    assert "one-sided Fisher exact" in text and "unnecessary yield" in text
    assert all(0.0 <= float(r["unnecessary_yield_rate"]) <= 1.0 for r in rows)


def test_show_opens_the_episodes_of_a_reproduction_cell(quick):
    tmp, out, _ = quick
    target = tmp / "cell.rrd"
    args = ["show", str(out), "--scenario", "merging", "--method", "qg-g4",
            "--iv-policy", "uniform", "--save", str(target)]  # fmt: skip
    assert cli.main(args) == 0
    assert len(RrdReader(target).recordings()) == EPISODES


def test_the_report_gives_each_cell_the_command_that_opens_its_collisions(quick):
    import html
    import re
    import shlex

    tmp, out, _ = quick
    page = (out / "report.html").read_text()
    assert "<th>open its collisions</th>" in page
    commands = [
        html.unescape(c)
        for c in re.findall(r"<code>(python -m repro show [^<]+)</code>", page)
    ]
    assert commands, "some cell of the quick run has a collision"
    argv = shlex.split(commands[0])[3:]
    target = tmp / "collisions.rrd"
    assert cli.main([*argv, "--save", str(target)]) == 0
    options = dict(zip(argv[2::2], argv[3::2], strict=True))  # after show RUN_DIR
    episodes = pq.read_table(out / "episodes" / "episodes.parquet").to_pylist()
    collided = [
        r
        for r in episodes
        if (r["scenario"], r["method"], r["iv_policy"], r["outcome"])
        == (
            options["--scenario"],
            options["--method"],
            options["--iv-policy"],
            "collision",
        )
    ]
    assert len(RrdReader(target).recordings()) == len(collided) > 0


def test_a_method_installed_later_never_enters_an_existing_run(
    quick, monkeypatch, capsys
):
    """The run's identity froze its method list: a plugin installed after it
    (here: one more registered method) is refused in one line, not added."""
    tmp, out, _ = quick
    before = (out / "robustness.csv").read_text()
    grown = {**methods(), "timid": methods()["idm"]}
    monkeypatch.setattr("repro.methods.methods", lambda: grown)
    monkeypatch.setattr("repro.reproduce.cells.registered_methods", lambda: grown)
    assert cli.main(_argv(tmp)) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: methods: ") and "timid" in err
    assert err.count("\n") == 1
    assert (out / "robustness.csv").read_text() == before


def test_the_aggregates_compare_qg_g4_with_every_method_across_tasks(quick):
    _, out, _ = quick
    with (out / "aggregates.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    others = set(robustness_methods()) - {"qg-g4"}
    for metric in ("collision", "time_to_goal"):
        pairs = {(r["better"], r["than"]) for r in rows if r["metric"] == metric}
        assert pairs == {("qg-g4", m) for m in others} | {(m, "qg-g4") for m in others}
    for r in rows:
        scenarios = len(
            paper.SCENARIO_METHODS if "learned" in r.values() else SCENARIOS
        )
        assert int(r["tasks"]) == len(ARMS) * scenarios
        assert float(r["low"]) <= float(r["probability"]) <= float(r["high"])
    assert "probability of improvement" in (out / "report.html").read_text()
