"""The paper's checkable claims, one row each, with a status and the numbers behind it.

Statuses: `reproduced`, `not reproduced`, `inconsistent within the paper` (two
of the paper's own statements or numbers cannot both hold) and `untestable`.
Analytic claims are computed with `qgame`; simulated ones from the run's
results table, episodes and calibration. Tests on the paper's rates treat each
as a sample of `paper.ASSUMED_EPISODES` episodes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import qgame
from qgame import analysis
from qgame.gates import GATES

from . import files, paper
from .metrics import Z_95

STATUSES = (
    "reproduced",
    "not reproduced",
    "inconsistent within the paper",
    "untestable",
)
GATE_NAMES = list(GATES)
GAME_MODELS = ("cg-epd", "cg-ms", "qg-g4", "qg-u1-1", "qg-u1-2", "qg-g4-blind")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and what the reproduction found."""

    id: str
    claim: str
    status: str
    numbers: str
    evidence: str

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"claim {self.id}: unknown status {self.status!r}")


def two_proportion_z(p1: float, p2: float, n1: int, n2: int) -> float:
    """Pooled two-proportion z statistic (0 when both rates are 0 or 1)."""
    pooled = (p1 * n1 + p2 * n2) / (n1 + n2)
    se = math.sqrt(pooled * (1 - pooled) * (1 / n1 + 1 / n2))
    return 0.0 if se == 0 else (p1 - p2) / se


def _pct(x: float | None) -> str:
    return "-" if x is None or math.isnan(x) else f"{100 * x:.1f}%"


def _cell(rows, scenario, method, iv_policy="uniform") -> dict:
    """The results-table row of one cell of the grid (every cell has one)."""
    for r in rows:
        if (r["scenario"], r["method"], r["iv_policy"]) == (
            scenario,
            method,
            iv_policy,
        ):
            return r
    raise KeyError(f"no results row for {scenario}, {method}, IV {iv_policy}")


def _inside(value: float, interval, tol: float = 1e-9) -> bool:
    """`value` in the closed interval, allowing for the bounds' rounding."""
    return interval[0] - tol <= value <= interval[1] + tol


def nash_equilibria() -> Claim:
    found = {g.name: qgame.pure_nash(g) for g in (qgame.MERGING, qgame.ROUNDABOUT)}
    ok = all(v == [(0, 1), (1, 0)] for v in found.values())
    numbers = "; ".join(
        f"{name}: " + ", ".join(f"s{j}{k}" for j, k in eqs)
        for name, eqs in found.items()
    )
    return Claim(
        "C01",
        "Each payoff table has exactly two pure Nash equilibria, s10 and s01",
        "reproduced" if ok else "not reproduced",
        numbers + " (they sit on the anti-diagonal of each table, the cells "
        "the paper calls 'the diagonal')",
        "python -m qgame nash --game merging; tests/qgame/test_games.py",
    )


def qg_u1_1_first_action(rows) -> Claim:
    analytic = {
        g.name: float(qgame.models.get("qg-u1-1").joint(g).sum(axis=1)[0])
        for g in (qgame.MERGING, qgame.ROUNDABOUT)
    }
    simulated = {
        s: _cell(rows, s, "qg-u1-1")["ev_first"] for s in ("merging", "roundabout")
    }
    ok = bool(np.allclose(list(analytic.values()), 1.0)) and all(
        v == 1.0 for v in simulated.values()
    )
    return Claim(
        "C02",
        "Under QG-U1-1 the EV always takes its first action (merge / accelerate)",
        "reproduced" if ok else "not reproduced",
        "P(EV first action): analytic "
        + ", ".join(f"{k} {v:g}" for k, v in analytic.items())
        + "; share of simulated episodes "
        + ", ".join(f"{k} {v:.3f}" for k, v in simulated.items()),
        "python -m qgame probs --model qg-u1-1; tests/regression",
    )


def qg_u1_2_equals_cg_epd(rows) -> list[Claim]:
    same = all(
        np.array_equal(
            qgame.models.get("qg-u1-2").joint(g), qgame.models.get("cg-epd").joint(g)
        )
        for g in (qgame.MERGING, qgame.ROUNDABOUT)
    )
    sims = []
    for s in ("merging", "roundabout"):
        a, b = _cell(rows, s, "qg-u1-2"), _cell(rows, s, "cg-epd")
        sims.append(f"{s}: CR {_pct(a['cr'])} vs {_pct(b['cr'])}")
    claims = [
        Claim(
            "C03",
            "QG-U1-2 behaves like CG-EPD (uniform over the four states)",
            "reproduced" if same else "not reproduced",
            "joint distributions identical (1/4 each) in both games; simulated "
            "with shared seeds: " + "; ".join(sims),
            "python -m qgame probs --model qg-u1-2; tests/qgame/test_models.py",
        )
    ]
    n = paper.ASSUMED_EPISODES
    for index, s in enumerate(("merging", "roundabout")):
        p1 = paper.RESULTS[(s, "qg-u1-2")]
        p2 = paper.RESULTS[(s, "cg-epd")]
        z_cr = two_proportion_z(p1.collision_rate, p2.collision_rate, n, n)
        z_sr = two_proportion_z(p1.success_rate, p2.success_rate, n, n)
        agree = abs(z_cr) < Z_95 and abs(z_sr) < Z_95
        claims.append(
            Claim(
                f"C04{'ab'[index]}",
                f"{s}: the paper's rates for QG-U1-2 and CG-EPD, two methods "
                "with the same decision distribution, agree within sampling error",
                "reproduced" if agree else "inconsistent within the paper",
                f"paper CR {_pct(p1.collision_rate)} vs {_pct(p2.collision_rate)} "
                f"(z = {z_cr:.2f}), SR {_pct(p1.success_rate)} vs "
                f"{_pct(p2.success_rate)} (z = {z_sr:.2f}); two-proportion test "
                f"at 5 %, n = {n} per cell assumed",
                "repro/claims.py::two_proportion_z; repro/paper.py",
            )
        )
    return claims


def payoff_ten() -> Claim:
    table = analysis.gate_pair_ev_payoffs(qgame.MERGING, np.pi / 2, "10")
    value = table[GATE_NAMES.index("I"), GATE_NAMES.index("Z")]
    tens = [
        f"({a}, {b})"
        for i, a in enumerate(GATE_NAMES)
        for j, b in enumerate(GATE_NAMES)
        if np.isclose(table[i, j], 10)
    ]
    return Claim(
        "C05",
        "QG-G4 at γ = π/2 from |10>: EV I, IV σz gives E[u_EV] = 10",
        "reproduced" if np.isclose(value, 10) else "not reproduced",
        f"E[u_EV](I, Z) = {value:g}; pairs reaching 10: {', '.join(tens)}",
        "python -m qgame gates --game merging --gamma pi/2 --psi0 10",
    )


def best_ev_gate() -> Claim:
    table = analysis.gate_pair_ev_payoffs(qgame.MERGING, np.pi / 2, "10")
    means = table.mean(axis=1)
    best = [GATE_NAMES[i] for i in np.flatnonzero(np.isclose(means, means.max()))]
    reach = [GATE_NAMES[i] for i in np.flatnonzero(np.isclose(table.max(axis=1), 10))]
    ok = best == ["I"] and reach == ["I"]
    return Claim(
        "C06",
        "The EV's expected payoff is maximised by the EV playing I at γ = π/2 "
        "(the reason given for the QG-G4 preset)",
        "reproduced" if ok else "not reproduced",
        "EV gates that reach 10 against some IV gate: "
        + ", ".join(reach)
        + "; mean E[u_EV] over the five IV gates: "
        + ", ".join(f"{g} {m:.2f}" for g, m in zip(GATE_NAMES, means, strict=True))
        + f" (best: {', '.join(best)})",
        "python -m qgame gates --game merging --gamma pi/2 --psi0 10",
    )


def sigma_x_sigma_y() -> Claim:
    x, y = GATE_NAMES.index("X"), GATE_NAMES.index("Y")
    diffs = {}
    for label, gamma in (("γ=0", 0.0), ("γ=π/2", np.pi / 2)):
        probs = analysis.gate_pair_probabilities(gamma, "10")
        diffs[label] = max(
            float(np.abs(probs[x] - probs[y]).max()),
            float(np.abs(probs[:, x] - probs[:, y]).max()),
        )
    ok = all(d < 1e-12 for d in diffs.values())
    return Claim(
        "C07",
        "σx and σy, though different, yield the same outcomes (QG-G4 from |10>)",
        "reproduced" if ok else "not reproduced",
        "largest difference in any outcome probability when σx is swapped for "
        "σy (either player): "
        + ", ".join(f"{k} {v:.3g}" for k, v in diffs.items())
        + "; the statement holds at: "
        + (", ".join(k for k, v in diffs.items() if v < 1e-12) or "no γ tried"),
        "python -m qgame gates --game merging --gamma pi/2 --psi0 10; "
        "tests/qgame/test_analysis.py",
    )


def uniform_input_gates() -> Claim:
    h = GATE_NAMES.index("H")
    spreads = {}
    for label, gamma in (("γ=0", 0.0), ("γ=π/2", np.pi / 2)):
        table = analysis.gate_pair_ev_payoffs(qgame.MERGING, gamma, "uniform")
        block = np.delete(np.delete(table, h, 0), h, 1)
        spreads[label] = float(block.max() - block.min())
    ok = all(s < 1e-12 for s in spreads.values())
    return Claim(
        "C08",
        "With a uniform input, the gates barely change the outcome except H",
        "reproduced" if ok else "not reproduced",
        "spread of E[u_EV] over the 16 pairs without H: "
        + ", ".join(f"{k} {v:.3g}" for k, v in spreads.items()),
        "python -m qgame gates --game merging --gamma pi/2 --psi0 uniform",
    )


def u1_extremes() -> Claim:
    gammas = np.linspace(0.0, np.pi / 2, 91)
    thetas = np.linspace(0.0, np.pi, 181)
    grid = analysis.u1_expected_ev_payoff(qgame.MERGING, gammas, thetas, 0.0)
    top = np.argwhere(np.isclose(grid, grid.max()))
    low = np.argwhere(np.isclose(grid, grid.min()))
    unique_max = len(top) == 1 and np.isclose(gammas[top[0][0]], 0.0)
    unique_max = unique_max and np.isclose(thetas[top[0][1]], np.pi / 2)
    min_at_u1_2 = bool(np.isclose(grid[-1, 0], grid.min()))
    return Claim(
        "C09",
        "On the QG-U1 payoff map, QG-U1-1 (γ=0, θ_EV=π/2) maximises and "
        "QG-U1-2 (γ=π/2, θ_EV=0) minimises E[u_EV]",
        "reproduced" if unique_max and min_at_u1_2 else "not reproduced",
        f"maximum {grid.max():g} at {len(top)} grid point(s); minimum "
        f"{grid.min():g} at {len(low)} of {grid.size} points, QG-U1-2 among them "
        "(the minimiser is not unique)",
        "repro/figures.py::u1_expected_payoff; tests/qgame/test_analysis.py",
    )


def initial_state_changes_surface() -> Claim:
    thetas = np.linspace(0.0, np.pi, 61)
    gammas = np.linspace(0.0, np.pi / 2, 16)
    base = analysis.u1_state_probabilities(thetas, gammas, "uniform")
    other = analysis.u1_state_probabilities(thetas, gammas, "10")
    diff = float(np.abs(base - other).max())
    return Claim(
        "C10",
        "Changing the initial state gives very different QG-U1 probability surfaces",
        "reproduced" if diff > 0.5 else "not reproduced",
        f"largest change of a state probability, uniform vs |10>: {diff:.2f}",
        "repro/claims.py::initial_state_changes_surface",
    )


def quantum_payoff_advantage() -> Claim:
    classical = {
        name: float(
            qgame.expected_payoffs(
                qgame.MERGING, qgame.models.get(name).joint(qgame.MERGING)
            )[0]
        )
        for name in ("cg-epd", "cg-ms")
    }
    g4 = float(analysis.gate_pair_ev_payoffs(qgame.MERGING, np.pi / 2, "10").max())
    u1 = float(
        analysis.u1_expected_ev_payoff(qgame.MERGING, [0.0], [np.pi / 2], 0.0).max()
    )
    ok = min(g4, u1) > max(classical.values())
    return Claim(
        "C11",
        "For some parameters both quantum models give the EV a higher expected "
        "payoff than the classical models (merging)",
        "reproduced" if ok else "not reproduced",
        f"E[u_EV]: CG-EPD {classical['cg-epd']:.2f}, CG-MS {classical['cg-ms']:.2f}, "
        f"QG-U1-1 {u1:.2f}, best QG-G4 pair {g4:.2f}",
        "python -m qgame probs --model cg-ms; python -m qgame gates --psi0 10",
    )


def cg_ms_state() -> Claim:
    ms = qgame.mixed_strategy(qgame.MERGING)
    uniform = np.outer([ms.ev_first, 1 - ms.ev_first], [0.5, 0.5])
    mixed = ms.joint()
    top_uniform = np.isclose(uniform[0, 0], uniform.max())
    top_mixed = mixed[0, 0] == mixed.max()
    return Claim(
        "C12",
        "CG-MS often ends in s00, the collision state (merging)",
        "reproduced" if top_uniform and top_mixed else "not reproduced",
        f"P(s00) = {uniform[0, 0]:.3f} with the uniform IV (tied with s01 as the "
        f"likeliest state), {mixed[0, 0]:.3f} with the mixed IV (the likeliest)",
        "python -m qgame probs --model cg-ms",
    )


def cg_ms_iv_policy(rows) -> Claim:
    parts, fits = [], {}
    for s in ("merging", "roundabout"):
        ref = paper.RESULTS[(s, "cg-ms")].collision_rate
        fits[s] = []
        for iv in ("uniform", "mixed"):
            r = _cell(rows, s, "cg-ms", iv)
            if _inside(ref, r["cr_ci"]):
                fits[s].append(iv)
            parts.append(
                f"{s} IV {iv}: ours {_pct(r['cr'])} [{_pct(r['cr_ci'][0])}, "
                f"{_pct(r['cr_ci'][1])}], calibration predicts "
                f"{_pct(r['predicted_cr'])}"
            )
        parts.append(f"{s} paper {_pct(ref)}")
    if fits and all("uniform" in v for v in fits.values()):
        status = "reproduced"
    elif any(v == ["mixed"] for v in fits.values()):
        status = "inconsistent within the paper"
    else:
        status = "not reproduced"
    fitted = "; ".join(
        f"{s} fits: {', '.join(v) or 'neither'}" for s, v in fits.items()
    )
    return Claim(
        "C13",
        "The CG-MS rows were obtained with the IV the text describes (50/50)",
        status,
        "; ".join(parts) + f". {fitted}",
        "python -m repro reproduce (rows cg-ms and cg-ms (IV mixed) of table.md)",
    )


def qg_g4_best(rows) -> list[Claim]:
    claims = []
    for index, s in enumerate(("merging", "roundabout")):
        members = [r for r in rows if r["scenario"] == s and r["source"] == "paper"]
        g4 = _cell(rows, s, "qg-g4")
        others = [r for r in members if r["method"] != "qg-g4"]
        lowest = min(r["cr"] for r in others)
        highest = max(r["sr"] for r in others)
        ok = g4["cr"] <= lowest and g4["sr"] >= highest
        ties = [r["method"] for r in others if r["cr"] == g4["cr"]]
        best = min(others, key=lambda r: r["cr"])
        z = two_proportion_z(g4["cr"], best["cr"], g4["episodes"], best["episodes"])
        listed = (
            ", ".join(f"{r['method']} {_pct(r['cr'])}/{_pct(r['sr'])}" for r in members)
            + (f"; CR tied with {', '.join(ties)}" if ties else "")
            + f"; z against the best other ({best['method']}) {z:.2f}"
        )
        claims.append(
            Claim(
                f"C14{'ab'[index]}",
                f"{s}: QG-G4 has the lowest CR and the highest SR of the methods "
                "in the paper's table",
                "reproduced" if ok else "not reproduced",
                f"CR/SR ours: {listed} ({len(members)} methods ran)",
                "python -m repro reproduce (table.md)",
            )
        )
    return claims


def qg_g4_equilibrium(episodes) -> Claim:
    shares = {}
    for s in ("merging", "roundabout"):
        for m in GAME_MODELS:
            members = [
                e
                for e in episodes
                if e["scenario"] == s
                and e["method"] == m
                and e["iv_policy"] == "uniform"
                and not e["error"]
            ]
            if members:
                hits = sum(
                    (e["ev_action"], e["iv_action"]) in ((0, 1), (1, 0))
                    for e in members
                )
                shares[(s, m)] = hits / len(members)
    ok = all(
        shares[(s, "qg-g4")] >= v
        for (s, _), v in shares.items()
        if (s, "qg-g4") in shares
    ) and any(m == "qg-g4" for _, m in shares)
    numbers = "; ".join(
        f"{s}: " + ", ".join(f"{m} {v:.1%}" for (s2, m), v in shares.items() if s2 == s)
        for s in ("merging", "roundabout")
    )
    return Claim(
        "C15",
        "QG-G4 reaches a Nash equilibrium (s01 or s10) more often than the other "
        "game models",
        "reproduced" if ok else "not reproduced",
        "share of episodes whose joint action is an equilibrium: " + numbers,
        "episodes.parquet columns ev_action, iv_action",
    )


def table_rows(rows) -> list[Claim]:
    claims = []
    number = 0
    for s in ("merging", "roundabout"):
        for m in paper.SCENARIO_METHODS[s]:
            number += 1
            ref = paper.RESULTS[(s, m)]
            r = _cell(rows, s, m)
            cid = f"T{number:02d}"
            text = (
                f"{s}, {m}: CR {_pct(ref.collision_rate)}, SR {_pct(ref.success_rate)}"
            )
            ok = not r["cr_flag"] and not r["sr_flag"]
            predicted = (
                f"; calibration predicts CR {_pct(r['predicted_cr'])}"
                if r["predicted_cr"] is not None
                else ""
            )
            claims.append(
                Claim(
                    cid,
                    text,
                    "reproduced" if ok else "not reproduced",
                    f"ours (n={r['episodes']}) CR {_pct(r['cr'])} "
                    f"[{_pct(r['cr_ci'][0])}, {_pct(r['cr_ci'][1])}], SR "
                    f"{_pct(r['sr'])} [{_pct(r['sr_ci'][0])}, {_pct(r['sr_ci'][1])}]"
                    + predicted,
                    "python -m repro reproduce (table.md)",
                )
            )
    return claims


def calibration_predictions(rows) -> list[Claim]:
    claims = []
    for index, s in enumerate(("merging", "roundabout")):
        parts, ok = [], True
        for r in rows:
            if r["scenario"] != s or r["predicted_cr"] is None:
                continue
            inside = _inside(r["predicted_cr"], r["cr_ci"])
            ok = ok and inside
            paper_cr = r["paper_cr"]
            parts.append(
                f"{r['label']}: predicted {_pct(r['predicted_cr'])}"
                + ("" if inside else " (outside)")
                + f", simulated {_pct(r['cr'])} [{_pct(r['cr_ci'][0])}, "
                f"{_pct(r['cr_ci'][1])}]"
                + ("" if paper_cr is None else f", paper {_pct(paper_cr)}")
            )
        claims.append(
            Claim(
                f"C16{'ab'[index]}",
                f"{s}: each game model's CR follows from its decision distribution "
                "and the outcome of each joint action (calibration)",
                "reproduced" if ok and parts else "not reproduced",
                "; ".join(parts),
                "python -m repro calibrate; repro/reproduce.py::"
                "predicted_collision_rate",
            )
        )
    return claims


def cor_mp_stuck(rows) -> Claim:
    r = _cell(rows, "merging", "cor-mp")
    failures = 1 - r["cr"] - r["sr"]
    return Claim(
        "C17",
        "COR-MP is conservative in merging and the EV is sometimes stuck",
        "reproduced" if failures >= 0.01 else "not reproduced",
        f"our COR-MP reconstruction: failure (stuck or timed out) {_pct(failures)}, "
        f"EV first action (merge) in {r['ev_first']:.1%} of episodes",
        "python -m repro run --method cor-mp --scenario merging",
    )


def real_time() -> Claim:
    model = qgame.models.get("qg-g4")
    context = qgame.models.Context(iv_gate="Z")
    n = 2000
    start = time.perf_counter()
    for _ in range(n):
        model.joint(qgame.MERGING, context)
    per_decision = (time.perf_counter() - start) / n
    return Claim(
        "C18",
        "QG-U1 and QG-G4 run in real time on a standard computer",
        "reproduced" if per_decision < 1e-3 else "not reproduced",
        f"one QG-G4 decision took {per_decision * 1e6:.1f} µs here (mean of {n})",
        "nox -s bench",
    )


def unpredictability() -> Claim:
    return Claim(
        "C19",
        "Quantum games are harder for an opponent to predict than classical ones",
        "untestable",
        "the paper gives no measure of predictability; the probabilities vary "
        "with θ and γ (C10, figure fig_state_probabilities), but for fixed "
        "parameters a quantum model is as predictable as a classical one",
        "-",
    )


def evaluate(rows: list[dict], episodes: list[dict]) -> list[Claim]:
    """Every claim, in the order of the paper's text, then the table's rows."""
    return [
        nash_equilibria(),
        qg_u1_1_first_action(rows),
        *qg_u1_2_equals_cg_epd(rows),
        payoff_ten(),
        best_ev_gate(),
        sigma_x_sigma_y(),
        uniform_input_gates(),
        u1_extremes(),
        initial_state_changes_surface(),
        quantum_payoff_advantage(),
        cg_ms_state(),
        cg_ms_iv_policy(rows),
        *qg_g4_best(rows),
        qg_g4_equilibrium(episodes),
        *calibration_predictions(rows),
        cor_mp_stuck(rows),
        real_time(),
        unpredictability(),
        *table_rows(rows),
    ]


def write_markdown(claims: list[Claim], path: Path) -> None:
    """claims.md: one table row per claim and a count per status."""
    lines = [
        "# Claims of the paper, checked",
        "",
        "| id | claim | status | numbers | shown by |",
        "|---|---|---|---|---|",
    ]
    for c in claims:
        cells = [c.id, c.claim, f"**{c.status}**", c.numbers, f"`{c.evidence}`"]
        lines.append("| " + " | ".join(x.replace("|", "/") for x in cells) + " |")
    lines += [
        "",
        "Counts: "
        + ", ".join(f"{s} {sum(c.status == s for c in claims)}" for s in STATUSES),
        "",
    ]
    files.write_text(path, "\n".join(lines))
