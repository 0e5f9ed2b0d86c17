"""Run configuration: the protocol and one section per scenario, from TOML.

Every simulation choice the protocol document (`docs/protocol.md`) states lives
here or in its scenario's config section (`repro.scenarios`), with its unit in
its name. Sections are validated strictly (`repro.schema`): an unknown key, a
value of the wrong type or an empty range is a `ConfigError` naming the key.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from repro.engine.estimate import Estimate
from repro.engine.safety import Safety
from repro.engine.uncertainty import Uncertainty
from repro.scenarios import SCENARIO_CLASSES
from repro.schema import ConfigError, build_section, choice, positive

CONFIG_DIR = Path(__file__).parent / "configs"
DEFAULT_CONFIG = CONFIG_DIR / "default.toml"
PROTOCOL_DIR = CONFIG_DIR / "protocols"
DEFAULT_PROTOCOL = "paper"
SCENARIOS = tuple(SCENARIO_CLASSES)
"""Every registered scenario's name, in registry order."""
LOOPS = ("per-method", "once", "receding")
"""The values of `protocol.decision` (docs/protocol.md, "The decision loop")."""
ENGINES = ("highway-env", "fast")
"""The values of `protocol.engine`: what steps the simulation. Both give the
same episodes (`repro.engine.fast`, the default); `highway-env` runs
highway-env's own code."""

__all__ = [
    "CONFIG_DIR",
    "DEFAULT_CONFIG",
    "ENGINES",
    "SCENARIOS",
    "ConfigError",
    "Protocol",
    "RunConfig",
    "config_from_dict",
    "load_config",
    "with_engine",
    "with_overrides",
    "with_protocol",
]


@dataclass(frozen=True)
class Protocol:
    """When the EV decides and how time advances (shared by every scenario)."""

    decision: str = "per-method"  # when the EV decides again, one of `LOOPS`
    observation_window_s: float = 1.0  # IV acts from t = 0; EV decides at its end
    policy_frequency_hz: float = 1.0  # receding decisions per second
    simulation_frequency_hz: float = 15.0  # highway-env's default integration rate
    max_duration_s: float = 20.0  # an episode still undecided by then is a failure
    stuck_after_s: float = 5.0  # EV below 0.5 m/s this long, not succeeded: failure
    background_vehicles: int = 0  # extra IDM vehicles (0: only the EV and the IV)
    engine: str = "fast"  # what steps the simulation, one of `ENGINES`

    def __post_init__(self) -> None:
        choice("protocol.decision", self.decision, LOOPS)
        choice("protocol.engine", self.engine, ENGINES)
        positive("protocol.observation_window_s", self.observation_window_s)
        positive("protocol.policy_frequency_hz", self.policy_frequency_hz)
        positive("protocol.simulation_frequency_hz", self.simulation_frequency_hz)
        positive("protocol.max_duration_s", self.max_duration_s)
        positive("protocol.stuck_after_s", self.stuck_after_s)
        if self.background_vehicles < 0:
            raise ConfigError("protocol.background_vehicles: must be >= 0")
        if self.policy_frequency_hz > self.simulation_frequency_hz:
            raise ConfigError(
                f"protocol.policy_frequency_hz: must be <= "
                f"protocol.simulation_frequency_hz ({self.simulation_frequency_hz}), "
                f"got {self.policy_frequency_hz}"
            )

    def decides_again(self, receding_trait: bool) -> bool:
        """Whether the EV decides again, a policy step after a decision:
        `once`: never; `receding`: always; `per-method`: if the method's
        `receding` trait says so (the baselines; the game models decide once)."""
        if self.decision == "per-method":
            return receding_trait
        return self.decision == "receding"


def _default_sections() -> dict[str, object]:
    return {name: cls.Config() for name, cls in SCENARIO_CLASSES.items()}


@dataclass(frozen=True)
class RunConfig:
    """Everything an episode depends on, besides its method, IV policy and seed."""

    protocol: Protocol = field(default_factory=Protocol)
    scenarios: Mapping[str, object] = field(default_factory=_default_sections)
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    estimate: Estimate = field(default_factory=Estimate)
    safety: Safety = field(default_factory=Safety)

    def __post_init__(self) -> None:
        step_s = 1.0 / self.protocol.simulation_frequency_hz
        if self.estimate.window_s < step_s:
            raise ConfigError(
                f"estimate.window_s: must be at least one simulation step "
                f"({step_s:g} s), got {self.estimate.window_s}"
            )
        unknown = sorted(set(self.scenarios) - set(SCENARIO_CLASSES))
        if unknown:
            raise ConfigError(
                f"scenario: unknown {unknown[0]!r}; allowed: {', '.join(SCENARIOS)}"
            )
        given = {**_default_sections(), **self.scenarios}
        sections = {name: given[name] for name in SCENARIO_CLASSES}  # registry order
        for name, section in sections.items():
            expected = SCENARIO_CLASSES[name].Config
            if not isinstance(section, expected):
                raise ConfigError(f"{name}: expected a {expected.__name__}")
        object.__setattr__(self, "scenarios", sections)
        background = self.protocol.background_vehicles
        for name, section in sections.items():
            spawn = getattr(section, "spawn", "conflict")
            if spawn != "conflict" and background:
                raise ConfigError(
                    f"protocol.background_vehicles: must be 0 when {name}.spawn is "
                    f"{spawn!r} (its traffic is highway-env's), got {background}"
                )

    def scenario(self, name: str):
        """The config section of scenario `name`."""
        if name not in SCENARIO_CLASSES:
            raise ConfigError(
                f"scenario: unknown {name!r}; allowed: {', '.join(SCENARIOS)}"
            )
        return self.scenarios[name]

    def to_dict(self) -> dict:
        """A plain, JSON-serialisable copy (ranges as lists): the TOML's layout."""
        plain = {"protocol": dataclasses.asdict(self.protocol)}
        for name, section in self.scenarios.items():
            plain[name] = dataclasses.asdict(section)
        plain["uncertainty"] = dataclasses.asdict(self.uncertainty)
        plain["estimate"] = dataclasses.asdict(self.estimate)
        plain["safety"] = dataclasses.asdict(self.safety)
        return plain


def load_config(
    path: str | Path | None = None, protocol: str | Path | None = None
) -> RunConfig:
    """Read and validate a TOML run config (the shipped default when `path` is
    None), with the protocol preset `protocol` (a name or a file) laid over it:
    a key the preset sets wins over the config's."""
    raw = _read_toml("config", Path(path) if path is not None else DEFAULT_CONFIG)
    if protocol is not None:
        raw = with_protocol(raw, protocol)
    return config_from_dict(raw)


def with_protocol(raw: dict, protocol: str | Path) -> dict:
    """The run config `raw` (nested dicts, as in TOML) with the protocol preset
    `protocol` (a name or a file) laid over it: a key the preset sets wins."""
    overlay = _read_toml("protocol", resolve_protocol(protocol))
    overlay.pop("description", None)
    raw = dict(raw)
    for section, values in overlay.items():
        if isinstance(values, dict) and isinstance(raw.get(section), dict):
            raw[section] = {**raw[section], **values}
        else:
            raw[section] = values
    return raw


def protocol_presets() -> dict[str, str]:
    """The shipped protocol presets, name -> one-line description."""
    return {
        path.stem: _read_toml("protocol", path).get("description", "")
        for path in sorted(PROTOCOL_DIR.glob("*.toml"))
    }


def resolve_protocol(name_or_path: str | Path) -> Path:
    """A protocol preset by shipped name (`uncertain`) or by file path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.is_file():
        if not path.is_file():
            raise ConfigError(f"protocol: no such file {str(path)!r}")
        return path
    shipped = PROTOCOL_DIR / f"{name_or_path}.toml"
    if not shipped.is_file():
        raise ConfigError(
            f"protocol: unknown {str(name_or_path)!r}; allowed: "
            f"{', '.join(protocol_presets())} or a .toml file"
        )
    return shipped


def _read_toml(what: str, path: Path) -> dict:
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"{what}: no such file {str(path)!r}") from None
    except IsADirectoryError:
        raise ConfigError(f"{what}: {str(path)!r} is a directory, not a file") from None
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{what}: {path} is not valid TOML ({error})") from None


def config_from_dict(raw: dict) -> RunConfig:
    """Build a `RunConfig` from nested dicts, rejecting unknown keys and bad types."""
    if not isinstance(raw, dict):
        raise ConfigError("config: expected a table")
    allowed = ("protocol", *SCENARIOS, "uncertainty", "estimate", "safety")
    unknown = sorted(set(raw) - set(allowed))
    if unknown:
        raise ConfigError(f"{unknown[0]}: unknown key; allowed: {', '.join(allowed)}")
    protocol = build_section(Protocol, raw.get("protocol", {}), "protocol.")
    sections = {
        name: build_section(cls.Config, raw[name], f"{name}.")
        for name, cls in SCENARIO_CLASSES.items()
        if name in raw
    }
    uncertainty = build_section(Uncertainty, raw.get("uncertainty", {}), "uncertainty.")
    estimate = build_section(Estimate, raw.get("estimate", {}), "estimate.")
    safety = build_section(Safety, raw.get("safety", {}), "safety.")
    return RunConfig(protocol, sections, uncertainty, estimate, safety)


def with_engine(config: RunConfig, engine: str | None) -> RunConfig:
    """`config` on `engine` (`protocol.engine`; None: the config's own)."""
    if engine is None or engine == config.protocol.engine:
        return config
    choice("--engine", engine, ENGINES)
    return with_overrides(config, {"protocol.engine": engine})


def with_overrides(config: RunConfig, overrides: Mapping[str, object]) -> RunConfig:
    """`config` with each `section.key` of `overrides` set to its value (a sweep's
    point, an environment's keyword): an unknown key is a `ConfigError`."""
    if not overrides:
        return config
    raw = json.loads(json.dumps(config.to_dict()))  # ranges as lists, as in TOML
    for key, value in overrides.items():
        section, _, name = str(key).partition(".")
        if section not in raw or name not in raw[section]:
            raise ConfigError(f"{key}: not a run-config key (section.key)")
        raw[section][name] = list(value) if isinstance(value, tuple) else value
    return config_from_dict(raw)
