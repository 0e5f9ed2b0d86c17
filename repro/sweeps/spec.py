"""Sweep files: a strict TOML grid of cells, validated before any work.

Past 300 lines for one reason: the whole grammar of a sweep file and one
error message for every way to get it wrong.
"""

from __future__ import annotations

import itertools
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

from repro.config import (
    CONFIG_DIR,
    SCENARIOS,
    ConfigError,
    RunConfig,
    config_from_dict,
    load_config,
    resolve_protocol,
    with_engine,
    with_overrides,
    with_protocol,
)
from repro.engine.iv_policies import IV_POLICIES
from repro.methods import MethodError, get_method, methods
from repro.methods.names import (
    FAMILIES,
    GATE_NAMES,
    IV_GATE_READINGS,
    method_name,
    noise_of,
    parameter_values,
)
from repro.sweeps.errors import SweepError
from repro.sweeps.tornado import CENTRE, KNOB, KNOB_VALUE, tornado_figure

SWEEP_DIR = Path(__file__).parent
PARAM = "param."  # prefix of the family parameters' columns in the sweep table
TOP_KEYS = ("description", "episodes", "seed", "base_config", "family", "params")
TOP_KEYS += ("grid", "vary", "figure")
FIGURE_KEYS = ("kind", "x", "y", "facet", "metrics", "rank")
FIGURE_KINDS = ("heatmap", "bars", "noise", "tornado")
PROTOCOL_AXIS = "protocol"  # a grid axis of protocol presets, laid over the base
SUMMARY_KEYS = ("scenario", "iv_policy", "episodes", "errors", "collisions")
SUMMARY_KEYS += ("successes", "failures", "collision_rate", "success_rate")
SUMMARY_KEYS += ("mean_headway_m",)


DEFAULT_OUT = Path("sweeps_out")
"""Where `python -m repro sweep` writes `<name>/` unless told otherwise."""


@dataclass(frozen=True)
class Cell:
    """One grid point: its run-config overrides, scenario, method and IV policy."""

    overrides: tuple[tuple[str, object], ...]
    scenario: str
    method: str
    iv_policy: str
    labels: tuple[tuple[str, str], ...]  # axis -> value as written, for figures
    params: tuple[tuple[str, object], ...]  # family parameters, as used


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file."""

    name: str
    description: str
    episodes: int
    seed: int
    base: RunConfig
    axes: tuple[tuple[str, tuple], ...]  # in grid order, every axis listed
    family: str | None
    params: tuple[tuple[str, str], ...]  # the family's fixed parameters
    figure: tuple[tuple[str, object], ...]
    raw: dict
    vary: tuple[tuple[str, tuple], ...] = ()  # one-at-a-time knobs and values

    def cells(self) -> list[Cell]:
        """Every cell, in grid order; with `vary`, each grid point at its centre
        and then at each knob's values, one knob at a time."""
        names = [name for name, _ in self.axes]
        moves: list[tuple] = [()]
        moves += [((k, v),) for k, values in self.vary for v in values]
        cells = []
        for point, move in itertools.product(
            itertools.product(*(values for _, values in self.axes)), moves
        ):
            chosen = dict(zip(names, point, strict=True))
            labels = tuple((k, _label(v)) for k, v in chosen.items())
            if self.vary:
                knob, value = move[0] if move else (CENTRE, "")
                labels += ((KNOB, knob), (KNOB_VALUE, _label(value)))
            overrides = tuple(
                (k, v) for k, v in chosen.items() if "." in k or k == PROTOCOL_AXIS
            )
            overrides += move
            if self.family:
                given = dict(self.params)
                given.update(
                    {
                        k: _text(v)
                        for k, v in chosen.items()
                        if k in FAMILIES[self.family]
                    }
                )
                method = method_name(self.family, given)
                params = tuple(parameter_values(self.family, given).items())
            else:
                method, params = chosen["method"], ()
            cells.append(
                Cell(
                    overrides,
                    chosen["scenario"],
                    method,
                    chosen["iv_policy"],
                    labels,
                    params,
                )
            )
        return cells


def resolve(name_or_path: str | Path) -> Path:
    """A sweep file by path, or a shipped one by name (`gate-pairs`, `x.toml`)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = SWEEP_DIR / f"{path.stem}.toml"
    if shipped.is_file():
        return shipped
    raise SweepError(
        f"sweep: no such file or shipped sweep {str(name_or_path)!r}; shipped: "
        f"{', '.join(shipped_sweeps())}"
    )


def shipped_sweeps() -> list[str]:
    """The names of the sweeps in `repro/sweeps/`."""
    return sorted(p.stem for p in SWEEP_DIR.glob("*.toml"))


def load_sweep(
    name_or_path: str | Path, protocol: str | None = None, engine: str | None = None
) -> Sweep:
    """Read and validate a sweep file; `protocol` is a preset laid over its base
    config (`repro.config.load_config`), `engine` its `protocol.engine`."""
    path = resolve(name_or_path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise SweepError(f"sweep: {path} is not valid TOML ({error})") from None
    return sweep_from_dict(raw, path.stem, path.parent, protocol, engine)


def sweep_from_dict(
    raw: dict,
    name: str,
    root: Path = SWEEP_DIR,
    protocol: str | None = None,
    engine: str | None = None,
) -> Sweep:
    """Validate a sweep given as nested dicts; `root` resolves `base_config` paths,
    `protocol` is a preset laid over the base config, `engine` its
    `protocol.engine` (None: the base config's)."""
    _known("", raw, TOP_KEYS)
    description = _typed("description", raw.get("description", ""), str)
    episodes = _typed("episodes", raw.get("episodes"), int)
    seed = _typed("seed", raw.get("seed", 0), int)
    if episodes < 1 or seed < 0:
        raise SweepError("episodes: must be >= 1; seed: must be >= 0")
    base_name = _typed("base_config", raw.get("base_config", "default"), str)
    base_path = root / base_name
    if not base_path.is_file():
        base_path = CONFIG_DIR / f"{Path(base_name).stem}.toml"
    base = with_engine(load_config(base_path, protocol), engine)
    family = raw.get("family")
    if family is not None and family not in FAMILIES:
        raise SweepError(f"family: unknown {family!r}; allowed: {', '.join(FAMILIES)}")
    params = _typed("params", raw.get("params", {}), dict)
    if params and family is None:
        raise SweepError("params: only with a family")
    if family:
        _known("params.", params, FAMILIES[family])
    fixed = {k: _text(v) for k, v in params.items()}
    axes = _axes(_typed("grid", raw.get("grid", {}), dict), family, base)
    if protocol is not None and PROTOCOL_AXIS in dict(axes):
        raise SweepError(
            f"protocol: the sweep has a grid.{PROTOCOL_AXIS} axis; give one or "
            "the other"
        )
    overlap = sorted(set(fixed) & {k for k, _ in axes})
    if overlap:
        raise SweepError(f"params.{overlap[0]}: also a grid axis; give it once")
    vary = _vary(_typed("vary", raw.get("vary", {}), dict), axes, base)
    figure = _figure(_typed("figure", raw.get("figure", {}), dict), axes, vary)
    sweep = Sweep(
        name,
        description,
        episodes,
        seed,
        base,
        axes,
        family,
        tuple(fixed.items()),
        figure,
        raw,
        vary,
    )
    for cell in sweep.cells():  # every method builds, every config validates
        _build_method(cell.method)
    if dict(figure).get("kind") == "noise" and all(
        noise_of(c.method)[1] == "none" for c in sweep.cells()
    ):
        raise SweepError("figure.kind: 'noise' needs methods named with noise=...")
    configs = {}
    for overrides in dict.fromkeys(cell.overrides for cell in sweep.cells()):
        try:
            configs[overrides] = point_config(base, overrides)
        except ConfigError as error:
            raise SweepError(f"{'vary' if vary else 'grid'}: {error}") from None
    for cell in sweep.cells():
        if dict(cell.labels).get(KNOB, CENTRE) != CENTRE:
            *centre, (key, value) = cell.overrides
            if configs[cell.overrides] == configs[tuple(centre)]:
                raise SweepError(f"vary.{key}: {_label(value)} is the centre's value")
    return sweep


def _vary(raw: dict, axes: tuple, base: RunConfig) -> tuple:
    """The one-at-a-time knobs: run-config keys, each with its values."""
    for key, values in raw.items():
        if "." not in key:
            raise SweepError(f"vary.{key}: not a run-config key (section.key)")
        _override_key(key, base, "vary")
        if key in dict(axes):
            raise SweepError(f"vary.{key}: also a grid axis; give it once")
        if not isinstance(values, list) or not values:
            raise SweepError(f"vary.{key}: expected a non-empty list of values")
        if len({repr(v) for v in values}) != len(values):
            raise SweepError(f"vary.{key}: a value is listed twice")
    return tuple((k, tuple(hashable(v) for v in vs)) for k, vs in raw.items())


def _axes(raw_grid: dict, family: str | None, base: RunConfig) -> tuple:
    allowed = ["scenario", "iv_policy", PROTOCOL_AXIS]
    allowed += list(FAMILIES[family]) if family else ["method"]
    for key, values in raw_grid.items():
        if "." not in key and key not in allowed:
            raise SweepError(
                f"grid.{key}: unknown axis; allowed: {', '.join(allowed)} or a "
                "run-config key such as protocol.decision"
            )
        if "." in key:
            _override_key(key, base)
        if key == "method" and values == "all":
            raw_grid = {**raw_grid, "method": list(methods())}
        elif not isinstance(values, list) or not values:
            raise SweepError(f"grid.{key}: expected a non-empty list of values")
        elif len({repr(v) for v in values}) != len(values):
            raise SweepError(f"grid.{key}: a value is listed twice")
    grid_ = dict(raw_grid)
    grid_.setdefault("scenario", list(SCENARIOS))
    grid_.setdefault("iv_policy", ["uniform"])
    if not family and "method" not in grid_:
        raise SweepError("grid.method: needed when no family is given")
    for key, allowed_values in (("scenario", SCENARIOS), ("iv_policy", IV_POLICIES)):
        for value in grid_[key]:
            if value not in allowed_values:
                raise SweepError(
                    f"grid.{key}: unknown {value!r}; allowed: "
                    f"{', '.join(allowed_values)}"
                )
    for value in grid_.get(PROTOCOL_AXIS, []):
        try:
            resolve_protocol(_typed(f"grid.{PROTOCOL_AXIS}", value, str))
        except ConfigError as error:
            raise SweepError(f"grid.{error}") from None
    for key in ("ev_gate", "iv_gate"):
        allowed_values = GATE_NAMES + (IV_GATE_READINGS if key == "iv_gate" else ())
        for value in grid_.get(key, []):
            if value not in allowed_values:
                raise SweepError(
                    f"grid.{key}: unknown {value!r}; allowed: "
                    f"{', '.join(allowed_values)}"
                )
    return tuple((k, tuple(hashable(v) for v in vs)) for k, vs in grid_.items())


def _figure(raw: dict, axes: tuple, vary: tuple = ()) -> tuple:
    if not raw:
        return ()
    _known("figure.", raw, FIGURE_KEYS)
    kind = raw.get("kind")
    if kind not in FIGURE_KINDS:
        raise SweepError(
            f"figure.kind: {kind!r} not allowed; allowed: {', '.join(FIGURE_KINDS)}"
        )
    if (kind == "tornado") != bool(vary):
        raise SweepError(
            "figure.kind: 'tornado' draws a sweep with a vary table, and a sweep "
            "with a vary table draws only 'tornado'"
        )
    if kind == "tornado":
        return tornado_figure(raw, axes)
    for key in ("metrics", "rank"):
        if key in raw:
            raise SweepError(f"figure.{key}: not used by kind {kind!r}")
    sizes = dict((k, len(v)) for k, v in axes)
    # "noise": rates against the noise level p of each cell's method, a line
    # per method, a panel per channel; the method (or noise) axis is its lines
    drawn = ("x", "y") if kind != "noise" else ()
    for key in ("x", "y"):
        if key in drawn and raw.get(key) not in sizes:
            raise SweepError(f"figure.{key}: must name a grid axis, got {raw.get(key)}")
        if key not in drawn and key in raw:
            raise SweepError(f"figure.{key}: not used by kind {kind!r}")
    facet = raw.get("facet")
    if facet is not None and facet not in sizes:
        raise SweepError(f"figure.facet: must name a grid axis, got {facet}")
    shown = {"scenario", facet, *(raw[k] for k in drawn)}
    shown |= set() if drawn else {"method", "noise"}
    for axis, size in sizes.items():
        if size > 1 and axis not in shown:
            raise SweepError(
                f"figure: axis {axis!r} has {size} values but is not on the figure"
            )
    chosen = (("kind", kind), *((k, raw[k]) for k in drawn))
    return chosen + ((("facet", facet),) if facet else ())


def _override_key(key: str, base: RunConfig, table: str = "grid") -> None:
    section, _, name = key.partition(".")
    sections = base.to_dict()
    if section not in sections or name not in sections[section]:
        raise SweepError(f"{table}.{key}: not a run-config key (section.key)")


def point_config(base: RunConfig, overrides: tuple) -> RunConfig:
    """`base` with a cell's overrides: its protocol preset first, then each
    `section.key` value."""
    given = dict(overrides)
    if PROTOCOL_AXIS in given:
        raw = json.loads(json.dumps(base.to_dict()))  # ranges as lists, as in TOML
        base = config_from_dict(with_protocol(raw, given.pop(PROTOCOL_AXIS)))
    return with_overrides(base, given)


def _build_method(name: str) -> None:
    try:
        get_method(name)
    except (MethodError, ValueError) as error:
        raise SweepError(f"grid: {error}") from None


def _known(prefix: str, raw: dict, allowed) -> None:
    unknown = sorted(set(raw) - set(allowed))
    if unknown:
        raise SweepError(
            f"{prefix}{unknown[0]}: unknown key; allowed: {', '.join(allowed)}"
        )


def _typed(key: str, value: object, kind: type):
    if isinstance(value, bool) or not isinstance(value, kind):
        raise SweepError(f"{key}: expected {kind.__name__}, got {value!r}")
    return value


def hashable(value: object) -> object:
    return tuple(value) if isinstance(value, list) else value


def _text(value: object) -> str:
    return repr(float(value)) if isinstance(value, int | float) else str(value)


def _label(value: object) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{v:g}" for v in value) + "]"
    return f"{value:g}" if isinstance(value, int | float) else str(value)
