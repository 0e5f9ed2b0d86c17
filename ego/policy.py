"""The one interface through which anything decides for the EV.

A policy has a readable `name`, a one-line `description`, its `traits` (what
kind of method it is, declared once and read by the runner, the claims, the
figures and the tests, like Axelrod's classifier), `decide(scene, rng)`
returning a `Decision`, and `params()`, the settings it was built with.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Traits:
    """What kind of method a policy is."""

    game_model: bool = False  # its decision comes from a qgame decision model
    receding: bool = False  # its own loop decides every policy step (the protocol's
    # `per-method` loop follows it; `once` and `receding` override it)
    observes_iv: bool = False  # reads the IV's state before deciding
    reads_iv_reading: bool = False  # decides on the reading of the IV's behaviour
    # (accelerating or not, `repro.engine.estimate`), which the misreading flips
    paper_label: str | None = None  # its row label in the paper's results table
    calibration: bool = False  # plays a fixed action to calibrate a scenario; no
    # comparison runs it (`repro.methods.forced`)
    learned: bool = False  # a trained policy (`repro.methods.trained`): compared
    # with the others beside the paper's ranking tests, never inside them


@dataclass(frozen=True)
class Decision:
    """One decision: the EV's action and, for game models, the joint it came from."""

    ev_action: int
    joint: np.ndarray | None = None  # (2, 2), P[j, k]; None for policies without a game
    detail: dict = field(default_factory=dict)  # e.g. {"iv_gate": "Z"}
    behaviour: object = None  # a behaviour of its own, instead of the scenario's


class Policy(Protocol):
    """Anything that decides for the EV."""

    name: str
    description: str
    traits: Traits

    def decide(self, scene, rng: np.random.Generator) -> Decision: ...

    def params(self) -> dict: ...
