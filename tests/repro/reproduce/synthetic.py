"""Small synthetic results tables for the claims, table and figure tests
(imported by name, not a conftest, so it cannot shadow another directory's).

`synthetic_rows(n)` gives one `ResultRow` per cell of the paper's section of
the grid, with our numbers equal to the paper's (Table III) at n episodes
per cell and joint-action counts from each method's exact distribution; a
test then changes the few numbers a claim depends on.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import qgame
from repro import paper
from repro.methods import methods
from repro.metrics import CellResult, wilson_interval
from repro.reproduce import paper_cells
from repro.reproduce.table import ResultRow

HEADWAY_M = 10.0
TIME_TO_GOAL_S = 10.0
MEASURES = (8.0, (7.5, 8.5), 0.8, 0, 0.0, (0.0, 0.3), 3.0, 2.0)
"""`CellResult`'s efficiency and surrogate-safety fields, for cells built by hand."""


def row(cell, n: int, collision_rate: float, success_rate: float, **extra) -> ResultRow:
    """A row for `cell` with rates rounded to n episodes."""
    collisions = round(collision_rate * n)
    successes = min(round(success_rate * n), n - collisions)
    ref = paper.RESULTS.get((cell.scenario, cell.method)) if not cell.ablation else None
    headway = extra.pop("mean_headway_m", None)
    if headway is None:
        headway = ref.mean_headway_m if ref and ref.mean_headway_m else HEADWAY_M
    result = CellResult(
        scenario=cell.scenario,
        method=cell.method,
        iv_policy=cell.iv_policy,
        episodes=n,
        errors=0,
        collisions=collisions,
        successes=successes,
        failures=n - collisions - successes,
        collision_rate=collisions / n,
        collision_rate_ci=wilson_interval(collisions, n),
        success_rate=successes / n,
        success_rate_ci=wilson_interval(successes, n),
        mean_headway_m=headway,
        iv_collisions=collisions,
        traffic_collisions=0,
        iv_collision_rate=collisions / n,
        traffic_collision_rate=0.0,
        mean_time_to_goal_s=TIME_TO_GOAL_S,
        mean_time_to_goal_s_ci=(TIME_TO_GOAL_S - 0.5, TIME_TO_GOAL_S + 0.5),
        mean_progress_ratio=0.8,
        unnecessary_yields=0,
        unnecessary_yield_rate=0.0,
        unnecessary_yield_rate_ci=wilson_interval(0, n),
        median_min_ttc_s=3.0,
        median_pet_s=2.0,
    )
    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(CellResult)}
    fields.update({k: extra.pop(k) for k in list(extra) if k in fields})
    values = dict(
        label=cell.label,
        section=cell.section,
        paper=ref,
        mean_headway_m_ci=(headway - 0.5, headway + 0.5),
        headway_sd_m=8.0,
        ev_first_share=1.0 if cell.method == "qg-u1-1" else 0.5,
        state_counts=_state_counts(cell, n),
        predicted_collision_rate=collisions / n if _is_game(cell.method) else None,
    )
    values.update(extra)
    return ResultRow(**fields, **values)


def _is_game(method: str) -> bool:
    return methods()[method].traits.game_model


def _state_counts(cell, n: int) -> tuple[int, int, int, int]:
    """Exact expected counts for game models that do not read the IV; QG-G4 always
    at an equilibrium; anything else uniform."""
    policy = methods()[cell.method]
    game = qgame.GAMES[cell.scenario]
    if policy.traits.observes_iv:
        return (0, n // 2, n - n // 2, 0)
    if policy.traits.game_model and cell.method != "qg-g4-blind":
        ev = policy.model.joint(game).sum(axis=1)
        iv = (
            [0.5, 0.5]
            if cell.iv_policy == "uniform"
            else [
                qgame.mixed_strategy(game).iv_first,
                1 - qgame.mixed_strategy(game).iv_first,
            ]
        )
        counts = [round(n * ev[j] * iv[k]) for j in (0, 1) for k in (0, 1)]
        counts[-1] += n - sum(counts)
        return tuple(counts)
    quarter = n // 4
    return (quarter, quarter, quarter, n - 3 * quarter)


def synthetic_rows(n: int = 1000) -> list[ResultRow]:
    """The paper's numbers as ours: paper rows at their rates, ablations far off."""
    rows = []
    for cell in paper_cells():
        ref = paper.RESULTS.get((cell.scenario, cell.method))
        if cell.section == "paper":
            rows.append(row(cell, n, ref.collision_rate, ref.success_rate))
        else:  # ablations: far from every paper rate
            rows.append(row(cell, n, 0.75, 0.2))
    return rows


def replace(rows, scenario, method, iv_policy="uniform", *, n=None, **changes):
    """`rows` with one row rebuilt: new rates (and n) or other fields changed."""
    out = []
    for r in rows:
        if (r.scenario, r.method, r.iv_policy) != (scenario, method, iv_policy):
            out.append(r)
            continue
        cell = next(
            c
            for c in paper_cells()
            if (c.scenario, c.method, c.iv_policy) == (scenario, method, iv_policy)
        )
        cr = changes.pop("collision_rate", r.collision_rate)
        sr = changes.pop("success_rate", r.success_rate)
        out.append(row(cell, n or r.episodes, cr, sr, **changes))
    return out


def consistent_paper_table() -> dict:
    """A paper table that an outcome model fits exactly (s00 collides, s01 and s10
    succeed, s11 is stuck) under the 50/50 IV, equal headways for equal models."""
    collision = np.array([1.0, 0.0, 0.0, 0.0])
    success = np.array([0.0, 1.0, 1.0, 0.0])
    table = {}
    for (scenario, method), ref in paper.RESULTS.items():
        policy = methods()[method]
        if policy.traits.game_model and not policy.traits.observes_iv:
            ev = policy.model.joint(qgame.GAMES[scenario]).sum(axis=1)
            w = np.outer(ev, [0.5, 0.5]).ravel()
            headway = None if ref.mean_headway_m is None else 6.0
            ref = paper.PaperRow(float(w @ collision), float(w @ success), headway)
        table[(scenario, method)] = ref
    return table
