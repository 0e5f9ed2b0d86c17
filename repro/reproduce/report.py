"""report.html: one self-contained page with the table, the claims and the figures.

Past 300 lines for one reason: the page is one document, and each of its
sections (measures, claims, robustness, aggregates, sweeps, decoherence) is a
short function beside the others.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

from repro.reproduce import learned, robustness
from repro.reproduce.cells import ARMS
from repro.reproduce.claims import Claim, counts, decoherence, power_banner
from repro.reproduce.cli import Settings
from repro.reproduce.robustness import RobustnessRow
from repro.reproduce.table import QUANTITIES, ResultRow, num, pct
from repro.rundir import files
from repro.sweeps import load_sweep, shipped_sweeps


def write_report(
    path: Path,
    settings: Settings,
    rows: list[ResultRow],
    figure_paths: list[Path],
    claim_rows: list[Claim],
    robust: list[RobustnessRow] = (),
    improvements: list = (),
) -> None:
    """One self-contained HTML page: the table, the figures inline, the claims."""
    banner = power_banner(claim_rows)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>Reproduction {html.escape(settings.run)}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
        "table{border-collapse:collapse;font-size:13px}"
        "td,th{border:1px solid #bbb;padding:3px 6px}img{max-width:100%}"
        ".flag{color:#b00;font-weight:bold}"
        ".banner{background:#fff3cd;border:1px solid #d39e00;padding:6px}</style>"
        "</head><body>",
        f"<h1>Reproduction of the paper's evaluation: run "
        f"<code>{html.escape(settings.run)}</code></h1>",
    ]
    if banner:
        parts.append(f"<p class='banner'>{html.escape(banner)}</p>")
    parts += [
        f"<p>{settings.episodes} episodes per cell, root seed {settings.seed}; "
        f"calibration {settings.calibration_episodes} episodes per joint action.</p>",
        "<h2>Results table (the paper's Table III)</h2>",
        _html_table([r for r in rows if r.section != "beyond"], settings),
    ]
    beyond = [r for r in rows if r.section == "beyond"]
    if beyond:
        parts += [
            "<h2>Beyond the paper</h2><p>Scenarios the paper has no rows for "
            "(ours only).</p>",
            _html_table(beyond, settings),
        ]
    parts += measures_section(rows)
    parts += claims_section(claim_rows)
    parts.append("<h2>Figures</h2>")
    for figure in figure_paths:
        parts.append(f"<h3>{html.escape(figure.stem)}</h3>{_inline_png(figure)}")
    if robust:
        parts += robustness_section(robust)
    if improvements:
        parts += aggregates_section(improvements)
    parts += sweep_section(Path(settings.sweeps_dir))
    parts.append("</body></html>\n")
    files.write_text(path, "\n".join(parts))


MEASURES_NOTE = (
    'Ours, beyond the paper (docs/protocol.md, "Measures of safety and '
    'efficiency"): the mean time to goal of the successes (95 % Student-t), the '
    "mean progress ratio (1: as fast as holding the initial speed), the share of "
    "episodes whose EV yielded where going was safe (the same episode replayed "
    "with the EV going; 95 % Wilson), and the medians of the minimum TTC (inf: "
    "never on a collision course) and of the PET; figure fig_safety_efficiency."
)


def measures_section(rows: list[ResultRow]) -> list[str]:
    """HTML for every row's efficiency and surrogate safety measures."""
    head = ("scenario", "method", "n", "CR", "SR", *robustness.MEASURE_HEAD)
    cells = [
        [r.scenario, r.label, str(r.episodes), pct(r.collision_rate),
         pct(r.success_rate), *robustness.measure_cells(r)]
        for r in rows
    ]  # fmt: skip
    return [
        "<h2>Safety and efficiency</h2>",
        f"<p>{html.escape(MEASURES_NOTE)}</p>",
        _plain_table(head, cells),
    ]


def claims_section(claim_rows: list[Claim]) -> list[str]:
    """HTML for the paper's claims and, apart, the self-checks, with counts."""
    parts = []
    for kind, title in CLAIM_SECTIONS:
        members = [c for c in claim_rows if c.kind == kind]
        if kind == "beyond" and not members:
            continue
        rows = [
            [
                c.id,
                c.claim,
                c.status + (f" ({c.qualifier})" if c.qualifier else ""),
                c.reading or "-",
                c.family or "-",
                "-" if c.p_adjusted is None else f"{c.p_adjusted:.3g}",
                "; ".join(_difference(d) for d in c.differences) or "-",
                c.test,
                c.numbers,
                c.evidence,
            ]
            for c in members
        ]
        parts += [f"<h2>{title}</h2>", _plain_table(CLAIM_HEAD, rows)]
        found = counts(claim_rows, kind)
        parts.append(
            "<p>"
            + ", ".join(f"{n} {html.escape(s)}" for s, n in found.items())
            + "</p>"
        )
    return parts


CLAIM_SECTIONS = (
    ("paper", "Claims of the paper"),
    ("self-check", "Self-checks"),
    ("beyond", "Beyond the paper: driving under decoherence"),
)
CLAIM_HEAD = (
    "id", "claim", "status", "reading", "family", "adjusted p",
    "differences [95% CI]", "test", "numbers", "shown by",
)  # fmt: skip


def _difference(d) -> str:
    """One difference as `label d [low, high]` (points for rates)."""
    if d.difference is None:
        return f"{d.label}: -"
    return f"{d.label}: {d.difference:+.3g} [{d.low:.3g}, {d.high:.3g}]"


def robustness_section(robust: list[RobustnessRow]) -> list[str]:
    """HTML for the robustness section: what QG-G4 adds arm by arm, then each
    arm's table and ranking claims."""
    parts = [
        "<h2>Robustness under uncertainty</h2><p>Every method in every arm of "
        "the factorial (uncertainty preset x decision loop x safety layer), with "
        "the ranking claims tested per arm (the figures fig_robustness, "
        "fig_safety_efficiency_&lt;arm&gt; and fig_calibration_&lt;preset&gt; "
        "above).</p>"
    ]
    found = robustness.rankings(robust)
    compared = learned.comparisons(robust, robustness.TARGET)
    parts.append("<h3>What QG-G4 adds</h3>")
    parts.append(f"<p>{html.escape(robustness.ADDED_NOTE)}</p>")
    parts.append(_plain_table(robustness.ADDED_HEAD, robustness.added(found)))
    for arm in ARMS:
        parts.append(f"<h3>{html.escape(arm.label)}</h3>")
        rows = [robustness.table_cells(r.row) for r in robust if r.arm == arm]
        parts.append(_plain_table(robustness.HEAD, rows))
        parts.append(f"<p>{html.escape(robustness.RANKING_NOTE)}</p><ul>")
        parts += [
            f"<li>{html.escape(scenario)}: <b>{html.escape(ranking.status)}</b>: "
            f"{html.escape(ranking.describe())}</li>"
            for a, scenario, ranking in found
            if a == arm
        ]
        parts.append("</ul>")
        mine = [c.describe() for c in compared if c.arm == arm]
        if mine:
            parts.append(f"<p>{html.escape(learned.NOTE)}</p><ul>")
            parts += [f"<li>{html.escape(text)}</li>" for text in mine]
            parts.append("</ul>")
    parts.append(f"<p>{html.escape(robustness.NOTE)}</p>")
    return parts


def aggregates_section(improvements: list) -> list[str]:
    """HTML for QG-G4 against every method across the robustness tasks."""
    rows = [
        [i.metric, i.better, i.than, str(i.tasks), f"{i.probability:.3f}",
         f"[{i.low:.3f}, {i.high:.3f}]"]
        for i in improvements
    ]  # fmt: skip
    return [
        "<h2>Across tasks: probability of improvement</h2><p>A task is a "
        "scenario x preset x decision loop of the robustness section; P(X better "
        "than Y) is averaged over the tasks (Agarwal et al. 2021), with a 95 % "
        "stratified-bootstrap interval; the figure fig_aggregates above adds the "
        "performance profiles of CR and time to goal (the successes' "
        "time_to_goal_s).</p>",
        _plain_table(
            ("metric", "X", "Y", "tasks", "P(X better than Y)", "95 % interval"),
            rows,
        ),
    ]


def _plain_table(head, rows) -> str:
    """An HTML table of text cells."""
    cells = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    lines = [f"<table><tr>{cells}</tr>"]
    for row in rows:
        lines.append(
            "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
        )
    return "".join(lines) + "</table>"


def sweep_section(sweeps_dir: Path) -> list[str]:
    """HTML for the shipped sweeps: a finished one's figure inline, else its command."""
    parts = ["<h2>Sweeps</h2>"]
    for name in shipped_sweeps():
        figure = sweeps_dir / name / f"{name}.png"
        description = html.escape(load_sweep(name).description)
        parts.append(f"<h3>{html.escape(name)}: {description}</h3>")
        if figure.is_file():
            parts.append(_inline_png(figure))
            if name == decoherence.SWEEP:
                parts += decoherence_section(decoherence.read_cells(sweeps_dir))
        else:
            parts.append(
                f"<p>not run yet: <code>python -m repro sweep --config "
                f"{html.escape(name)}</code> writes "
                f"<code>{html.escape(str(figure))}</code></p>"
            )
    return parts


def decoherence_section(cells) -> list[str]:
    """HTML for the decoherence sweep's thresholds: per protocol, scenario and
    channel, the smallest p at which QG-G4's CR is no longer significantly
    below each comparison row's (the claims D01, ... above test them);
    nothing without cells."""
    if not cells:
        return []
    rows = []
    for protocol in dict.fromkeys(c.protocol for c in cells):
        for scenario in dict.fromkeys(c.result.scenario for c in cells):
            for channel in decoherence.channels(cells):
                found = decoherence.thresholds(cells, protocol, scenario, channel)
                if found:
                    rows.append([protocol, scenario, channel, *map(_threshold, found)])
    head = ("protocol", "scenario", "channel")
    head += tuple(f"p* vs {name}" for name in decoherence.COMPETITORS)
    return [
        "<h4>Driving under decoherence</h4><p>p*: the smallest noise level at "
        "which QG-G4's collision rate is no longer significantly below the "
        "noiseless comparison row's (one-sided Fisher exact tests, Holm-adjusted "
        "per protocol, scenario and channel; the claims D01, ... under Beyond the "
        "paper give every test).</p>",
        _plain_table(head, rows),
    ]


def _threshold(t) -> str:
    return "none in [0, 1]" if t.p is None else f"{t.p:g}"


def _inline_png(path: Path) -> str:
    """An <img> carrying the PNG at `path` itself (the page stays self-contained)."""
    data = base64.b64encode(path.read_bytes()).decode()
    return f"<img alt='{html.escape(path.stem)}' src='data:image/png;base64,{data}'>"


def show_command(settings: Settings, row: ResultRow, outcome: str) -> str:
    """The command that opens a cell's episodes with `outcome` in the viewer."""
    return (
        f"python -m repro show {settings.out} --scenario {row.scenario} "
        f"--method '{row.method}' --iv-policy {row.iv_policy} --outcome {outcome}"
    )


def _html_table(rows: list[ResultRow], settings: Settings) -> str:
    recorded = settings.rrd != "none"
    head = (
        "<table><tr><th>scenario</th><th>method</th><th>source</th><th>n</th>"
        "<th>CR ours [95% CI]</th><th>CR paper</th><th>SR ours [95% CI]</th>"
        "<th>SR paper</th><th>HD ours m</th><th>HD paper m</th>"
        + ("<th>open its collisions</th>" if recorded else "")
        + "</tr>"
    )
    body = []
    for r in rows:
        cells = [r.scenario, html.escape(r.label), r.source, r.episodes]
        for q, fmt in zip(QUANTITIES, (pct, pct, num), strict=True):
            low, high = r.interval(q)
            cells.append(f"{fmt(getattr(r, q))} [{fmt(low)}, {fmt(high)}]")
            mark = " class='flag'" if r.outside(q) else ""
            cells.append(f"<span{mark}>{fmt(r.paper_value(q))}</span>")
        if recorded:
            command = html.escape(show_command(settings, r, "collision"))
            cells.append(f"<code>{command}</code>" if r.collisions else "none")
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    note = "<p>Red: the paper's value lies outside our 95 % interval.</p>"
    has_paper = any(r.paper is not None for r in rows)
    return head + "".join(body) + "</table>" + (note if has_paper else "")
