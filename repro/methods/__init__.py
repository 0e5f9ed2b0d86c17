"""Every method that can drive the EV, by name: the one registry.

A method name is one of:
- a registered name: the game policies (`repro.methods.game`, one per qgame
  preset plus the QG-G4 ablation), then the baselines (`baselines`), then the
  methods installed packages declare in the entry-point group
  `qgame_driving.methods`;
- a parameterised game method, `qg-u1[gamma=pi/4,...]` (`repro.methods.names`);
- a trained policy: `learned`, the one the project ships, or `policy:PATH`, a
  policy file (`repro.methods.trained`);
- an outside factory, `package.module:factory`, called with no arguments.

Whatever it is, `get_method` returns a `ego.policy.Policy`; a name that is
none of these is a `MethodError` that says what is allowed.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import re

from ego.policy import Policy, Traits
from repro.methods.forced import FORCED
from repro.methods.game import game_policies, parameterised
from repro.methods.names import is_parameterised
from repro.methods.trained import SHIPPED, PolicyFileError, is_trained, trained_policy

ENTRY_POINT_GROUP = "qgame_driving.methods"
_SPEC = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


class MethodError(ValueError):
    """A method name or outside factory that cannot give a policy."""


@functools.cache
def methods() -> dict[str, Policy]:
    """Every registered method by name: game models, baselines, installed plugins."""
    from baselines import baseline_policies

    registered = {**game_policies(), **baseline_policies()}
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        if entry.name in registered:
            raise MethodError(
                f"method: entry point {entry.name!r} ({entry.value}) clashes with "
                "a method of the project"
            )
        registered[entry.name] = _checked(entry.name, entry.load())
    return registered


def get_method(name: str) -> Policy:
    """The policy called `name` (see the module docstring for what a name is)."""
    if not isinstance(name, str) or not name:
        raise MethodError(f"method: expected a non-empty name, got {name!r}")
    known = methods()
    if name in known:
        return known[name]
    if name in FORCED:
        return FORCED[name]
    if is_parameterised(name):
        return parameterised(name)
    if is_trained(name):
        try:
            return trained_policy(name)
        except PolicyFileError as error:
            raise MethodError(str(error)) from None
    if ":" in name:
        return _from_spec(name)
    raise MethodError(
        f"method: unknown {name!r}; allowed: {', '.join([*known, *SHIPPED])}, "
        "FAMILY[...], policy:PATH or package.module:factory"
    )


def shipped_policies() -> list[str]:
    """The trained policies shipped with the package (not in `methods()`: the
    fixed point and `method = "all"` keep to the hand-written methods)."""
    return list(SHIPPED)


def drives(name: str, scenario: str) -> bool:
    """Whether the method `name` can play the EV in `scenario`: every method
    can, but a trained policy only where its file has a network."""
    if not is_trained(name):
        return True
    return scenario in get_method(name).networks


def is_learned(name: str) -> bool:
    """Whether the method `name` is a trained policy (by its name, or its
    traits); never raises, like `calibrates`."""
    if is_trained(name):
        return True
    try:
        return get_method(name).traits.learned
    except (MethodError, ValueError):
        return False


def calibrates(name: str) -> bool:
    """Whether the method `name` is a calibration instrument (no decision model).

    Never raises: a name no longer resolvable (an uninstalled plugin's, in an
    old run's table) is not an instrument.
    """
    if name in FORCED:
        return True
    registered = methods().get(name)
    return registered is not None and registered.traits.calibration


def game_models() -> list[str]:
    """The registered methods whose decision comes from a qgame model."""
    return [name for name, policy in methods().items() if policy.traits.game_model]


@functools.cache
def _from_spec(spec: str) -> Policy:
    """Import `package.module` and call its `factory()`."""
    if not _SPEC.match(spec):
        raise MethodError(
            f"method: {spec!r} is not package.module:factory (Python names only)"
        )
    module_name, _, attribute = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise MethodError(
            f"method {spec!r}: cannot import {module_name} ({error})"
        ) from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise MethodError(f"method {spec!r}: {module_name} has no callable {attribute}")
    return _checked(spec, factory)


def _checked(name: str, factory) -> Policy:
    """The policy `factory()` returns, checked against `ego.policy.Policy`."""
    try:
        policy = factory()
    except Exception as error:
        raise MethodError(
            f"method {name!r}: the factory raised {type(error).__name__}: {error}"
        ) from None
    missing = [
        attr
        for attr in ("name", "description", "traits", "decide", "params")
        if not hasattr(policy, attr)
    ]
    if missing:
        raise MethodError(
            f"method {name!r}: the factory's policy lacks {', '.join(missing)} "
            "(see ego.policy.Policy)"
        )
    if not isinstance(policy.traits, Traits):
        raise MethodError(f"method {name!r}: traits must be an ego.policy.Traits")
    return policy
