"""The game policies: qgame's decision models played by the EV.

Each takes the joint distribution over s00..s11 from its `qgame.models`
model and draws the EV's action from the marginal with the episode's own
generator (paper: the final ego decision follows the model's probability).
The named ones derive from `qgame.models.REGISTRY`; `parameterised` builds
the `qg-u1[...]` and `qg-g4[...]` families (`repro.methods.names`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

import qgame
from ego.policy import Decision, Traits
from qgame.models import QGG4, QGU1, Context, DecisionModel
from repro.methods.names import GATE_NAMES, parameter_values, parse_method_name

GAME = Traits(game_model=True)
READS_READING = Traits(game_model=True, observes_iv=True, reads_iv_reading=True)
PAPER_LABELS = {
    "cg-epd": "CG-EPD",
    "cg-ms": "CG-MS",
    "qg-u1-1": "QG-U1-1",
    "qg-u1-2": "QG-U1-2",
    "qg-g4": "QG-G4",
}
"""The paper's row label of each qgame preset."""


@dataclass(frozen=True)
class GamePolicy:
    """A qgame decision model played by the EV."""

    name: str
    model: DecisionModel
    description: str
    traits: Traits = field(default=GAME)

    def context(self, scene, rng: np.random.Generator) -> Context:
        return Context()

    def decide(self, scene, rng: np.random.Generator) -> Decision:
        context = self.context(scene, rng)
        joint = self.model.joint(scene.scenario.game, context)
        marginal = joint.sum(axis=1)
        action = int(rng.random() >= marginal[0])
        detail = {"iv_gate": context.iv_gate} if context.iv_gate else {}
        return Decision(action, joint, detail)

    def params(self) -> dict:
        return self.model.params()


@dataclass(frozen=True)
class ObservedGatePolicy(GamePolicy):
    """QG-G4 with the IV's gate read off the IV's observed behaviour.

    The EV reads the perceived scene's estimate of the IV's acceleration (a
    sliding window over its perceived speeds, `repro.engine.estimate`). Read
    as accelerating (above +0.5 m/s^2 by default), the IV is taken to play its
    first action and gets gate I, which makes the EV yield (s10); otherwise it
    gets sigma_z, which makes the EV go first (s01); an unsure reading follows
    the protocol's `estimate.unsure`. Both mappings follow from the QG-G4
    preset (EV plays I, gamma = pi/2, psi0 = |10>).
    """

    traits: Traits = field(default=READS_READING)

    def context(self, scene, rng):
        return Context(iv_gate="I" if scene.extras["iv_accelerating"] else "Z")


@dataclass(frozen=True)
class BlindGatePolicy(GamePolicy):
    """QG-G4 ablation: the IV's gate drawn uniformly from {I, sx, sy, sz, H}."""

    def context(self, scene, rng):
        return Context(iv_gate=GATE_NAMES[int(rng.integers(len(GATE_NAMES)))])


def game_policies() -> dict[str, GamePolicy]:
    """Every named game-model method: each qgame preset, then the QG-G4 ablation."""
    policies = {}
    for name, preset in qgame.models.REGISTRY.items():
        model = preset.build()
        label = PAPER_LABELS.get(name)
        needs_gate = isinstance(model, QGG4) and model.iv_gate is None
        cls = ObservedGatePolicy if needs_gate else GamePolicy
        traits = Traits(
            game_model=True,
            observes_iv=needs_gate,
            reads_iv_reading=needs_gate,
            paper_label=label,
        )
        description = f"{label or name}: {preset.description}"
        if needs_gate:
            description += "; the IV's gate read off its observed acceleration"
        policies[name] = cls(name, model, description, traits)
    policies["qg-g4-blind"] = BlindGatePolicy(
        "qg-g4-blind",
        qgame.models.get("qg-g4"),
        "QG-G4 ablation: the IV's gate drawn uniformly from the five gates",
    )
    return policies


@functools.cache
def parameterised(name: str) -> GamePolicy:
    """Build the game policy named `qg-u1[...]` or `qg-g4[...]`."""
    family, params = parse_method_name(name)
    v = parameter_values(family, params)
    if family == "qg-u1":
        model = QGU1(
            v["theta_ev"], v["theta_iv"], v["gamma"], v["psi0"], v["noise"], name=name
        )
        return GamePolicy(name, model, f"QG-U1 with {params or 'defaults'}")
    iv_gate = None if v["iv_gate"] in ("observed", "blind") else v["iv_gate"]
    model = QGG4(v["ev_gate"], iv_gate, v["gamma"], v["psi0"], v["noise"], name=name)
    cls = {"observed": ObservedGatePolicy, "blind": BlindGatePolicy}
    return cls.get(v["iv_gate"], GamePolicy)(name, model, f"QG-G4 with {params}")
