"""Ego policies that use no game: IDM, MOBIL and a COR-MP reconstruction.

Each implements `repro.policy.Policy` and picks one of the scenario's two EV
actions (0: go, 1: yield) at every policy step. See `docs/baselines.md`.
"""

from .cor_mp import CorMpParameters, CorMpPolicy
from .drivers import IdmParameters, MobilParameters
from .idm import IdmPolicy
from .mobil import MobilPolicy


def baseline_policies() -> dict:
    """Every baseline by name."""
    policies = (IdmPolicy(), MobilPolicy(), CorMpPolicy())
    return {policy.name: policy for policy in policies}


__all__ = [
    "CorMpParameters",
    "CorMpPolicy",
    "IdmParameters",
    "IdmPolicy",
    "MobilParameters",
    "MobilPolicy",
    "baseline_policies",
]
