"""An output directory and the invocation writing it: identity, lock, manifest.

Every command that writes results (`run`, `calibrate`, `sweep`, `reproduce`)
opens its directory with `RunDir` before any work:

- **lock** (`.lock`): held with `fcntl.flock` for the whole invocation and
  holding the owner's pid, host and start time. A second invocation into the
  same directory is refused (exit 2) naming the owner; a lock left by a
  process that is gone (killed, crashed) is taken over with a warning.
- **identity** (`identity.json`): what the run is, from `identity()`: the
  resolved config (sha256 and content), root seed, scenarios, methods with
  their parameters, IV policies, protocol, episode count, package versions.
  A resume must ask for the same run: the first difference is refused in one
  line naming its option. With `grow=True` a superset is accepted instead
  (more episodes, more scenarios, methods or IV policies; every earlier row
  is kept). A different package version warns and is recorded in the
  manifest; it never refuses.
- **manifest** (`manifest.json`): one entry per invocation, appended, never
  rewritten: command, start, end, wall time, status, workers actually used,
  load average, what was resumed or grown; an invocation that was killed is
  marked so by the next one.

The checks of user-given paths every command makes first (`out_dir`,
`run_name`, `config_file`) are here too. Errors are `RunError`: one line.
"""

from __future__ import annotations

import datetime as dt
import fcntl
import hashlib
import importlib.metadata
import json
import os
import re
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

from . import files

IDENTITY = "identity.json"
MANIFEST = "manifest.json"
LOCK = ".lock"
FORMAT = 1  # of identity.json; a change refuses resumes of older directories
VERSIONED = ("qgame-driving", "numpy", "highway-env", "gymnasium", "pyarrow")
"""Packages whose versions an identity records (with Python and the git commit)."""
DERIVED = ("config_sha256", "protocol", "versions")
"""Identity fields not compared: derived from `config`, or only warned about."""
COMPARED = ("config", "root_seed", "scenarios", "methods", "iv_policies", "episodes")
"""The common fields, compared in this order after `format`, `kind` and the
kind-specific fields."""
GROWABLE_COUNTS = ("episodes", "calibration_episodes")
GROWABLE_SETS = ("scenarios", "methods", "iv_policies")
OPTIONS = {
    "kind": "--out",
    "format": "--out",
    "config": "--config",
    "root_seed": "--seed",
    "scenarios": "--scenario",
    "methods": "--method",
    "iv_policies": "--iv-policy",
    "episodes": "--episodes",
    "calibration_episodes": "--calibration-episodes",
    "robustness_episodes": "--robustness-episodes",
}
"""The command-line option that sets each identity field (for messages)."""
RUN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


class RunError(RuntimeError):
    """A run that cannot start: reported in one line, exit status 2."""


# --- paths given by the user -------------------------------------------------


def out_dir(option: str, text: str | Path) -> Path:
    """`text` as an output directory: created if missing, proven writable."""
    if not str(text).strip():
        raise RunError(f"{option}: empty; give a directory path")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise RunError(f"{option}: {path} exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise RunError(
            f"{option}: cannot write to {path} ({error.strerror or error})"
        ) from None
    return path


def run_name(option: str, name: str) -> str:
    """`name` if it is a safe directory name (no separators, no `..`)."""
    if not RUN_NAME.fullmatch(name or ""):
        raise RunError(
            f"{option}: {name!r} is not a run name; allowed: letters, digits, "
            "'.', '_' and '-', starting with a letter or digit (no '/', no '..')"
        )
    return name


def config_file(option: str, text: str | Path | None) -> Path | None:
    """`text` as a readable file (None stays None: the shipped default)."""
    if text is None:
        return None
    if not str(text).strip():
        raise RunError(f"{option}: empty; give a TOML file")
    path = Path(text)
    if not path.exists():
        raise RunError(f"{option}: no such file {str(path)!r}")
    if not path.is_file():
        raise RunError(f"{option}: {path} is not a file")
    try:
        with path.open("rb"):
            pass
    except OSError as error:
        raise RunError(f"{option}: cannot read {path} ({error.strerror})") from None
    return path


# --- identity ----------------------------------------------------------------


def identity(
    kind: str,
    *,
    config,
    root_seed: int,
    scenarios: Iterable[str],
    methods: Mapping[str, dict],
    iv_policies: Iterable[str],
    episodes: int,
    **extra,
) -> dict:
    """What a run is, as plain JSON data (see the module docstring).

    `methods` maps each method name to its parameters (`method_params`);
    `extra` holds kind-specific fields (a sweep's file, a reproduction's
    calibration size), compared like the others.
    """
    content = config.to_dict()
    return _plain(
        {
            "format": FORMAT,
            "kind": kind,
            **extra,
            "config_sha256": hashlib.sha256(_canonical(content)).hexdigest(),
            "config": content,
            "root_seed": root_seed,
            "scenarios": sorted(set(scenarios)),
            "methods": dict(methods),
            "iv_policies": sorted(set(iv_policies)),
            "protocol": content["protocol"],
            "episodes": episodes,
            "versions": versions(),
        }
    )


def method_params(names: Iterable[str]) -> dict[str, dict]:
    """{name: get_method(name).params()} for every distinct name."""
    from .methods import get_method

    return {name: get_method(name).params() for name in dict.fromkeys(names)}


def versions() -> dict[str, str]:
    """Python, the git commit of the checkout (if any) and `VERSIONED`."""
    found = {"python": sys.version.split()[0], "git_commit": _git_commit()}
    for name in VERSIONED:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def difference(
    recorded: dict,
    asked: dict,
    *,
    where: str,
    grow: bool = False,
    labels: Mapping[str, str] = OPTIONS,
    grow_hint: str = "--grow",
) -> str | None:
    """The first difference a resume may not accept, as a one-line message
    naming its option; None if `asked` may continue `recorded`. `grow_hint`
    says how to grow a run (for a command without `--grow`: where to go)."""
    known = ("format", "kind", *COMPARED)
    extra = sorted({*recorded, *asked} - {*known, *DERIVED})
    for key in ("format", "kind", *extra, *COMPARED):
        old, new = recorded.get(key), asked.get(key)
        if old == new:
            continue
        label = labels.get(key, key)
        if key in GROWABLE_COUNTS and _ints(old, new):
            if grow and new > old:
                continue
            hint = (
                f"; to add episodes: {grow_hint}"
                if new > old
                else "; a run never shrinks"
            )
            what = key.replace("_", " ")
            return (
                f"{label}: {where} was made with {old} {what} per cell, not {new}{hint}"
            )
        if key in GROWABLE_SETS and _collections(old, new):
            changed = _changed_params(old, new)
            if changed:
                return f"{label} {changed[0]}: {where} ran it with {changed[1]}"
            if grow and set(old) <= set(new):
                continue
            hint = (
                f"; to add to it: {grow_hint}"
                if set(old) <= set(new)
                else "; a resume never drops rows"
            )
            return (
                f"{label}: {where} was made with {_names(old)}, not {_names(new)}{hint}"
            )
        if isinstance(old, dict) and isinstance(new, dict):
            path, a, b = _first_difference(old, new)
            return (
                f"{label}: {where} was made with another {key} "
                f"({path}: {_short(a)} there, {_short(b)} here)"
            )
        what = key.replace("_", " ")
        return f"{label}: {where} was made with {what} {_short(old)}, not {_short(new)}"
    return None


def growth(recorded: dict, asked: dict) -> dict:
    """What `asked` adds to `recorded` (for the manifest): counts and members."""
    grown = {}
    for key in GROWABLE_COUNTS:
        if _ints(recorded.get(key), asked.get(key)) and asked[key] > recorded[key]:
            grown[key] = [recorded[key], asked[key]]
    for key in GROWABLE_SETS:
        added = [v for v in asked.get(key, ()) if v not in recorded.get(key, ())]
        if added:
            grown[key] = added
    return grown


def version_changes(recorded: dict, asked: dict) -> list[str]:
    """'numpy 2.3.0 there, 2.4.1 here' for every recorded version that changed."""
    return [
        f"{name} {recorded.get(name)} there, {asked.get(name)} here"
        for name in dict.fromkeys([*recorded, *asked])
        if recorded.get(name) != asked.get(name)
    ]


# --- lock --------------------------------------------------------------------


class DirLock:
    """An exclusive `flock` on `path`, whose content names the holder."""

    def __init__(self, path: Path, where: str, option: str = "--out"):
        self.path = path
        self.where = where
        self.option = option
        self.fd: int | None = None

    def acquire(self) -> dict | None:
        """Take the lock; return the previous holder's record if a lock left by
        a process that is gone was taken over, else None."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = _read_owner(fd)
                os.close(fd)
                raise RunError(
                    f"{self.option}: {self.where} is being written by {_owner(owner)}; "
                    "wait for it to end or choose another directory"
                ) from None
            if _same_file(fd, self.path):
                break
            os.close(fd)  # its holder removed it between our open and flock
        previous = _read_owner(fd)
        if previous and previous.get("host") != socket.gethostname():
            os.close(fd)
            raise RunError(
                f"{self.option}: {self.where} is locked by {_owner(previous)}, another "
                f"host; if that run is gone, delete {self.path}"
            )
        record = {"pid": os.getpid(), "host": socket.gethostname(), "since": _now()}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(record) + "\n").encode(), 0)
        self.fd = fd
        return previous or None

    def release(self) -> None:
        if self.fd is None:
            return
        self.path.unlink(missing_ok=True)
        os.close(self.fd)
        self.fd = None


def _read_owner(fd: int) -> dict:
    try:
        data = os.pread(fd, 4096, 0)
        owner = json.loads(data) if data.strip() else {}
    except (OSError, ValueError):
        return {}
    return owner if isinstance(owner, dict) else {}


def _owner(owner: dict) -> str:
    if not owner:
        return "another process (its record is empty)"
    return (
        f"pid {owner.get('pid')} on host {owner.get('host')} "
        f"(since {owner.get('since')})"
    )


def _same_file(fd: int, path: Path) -> bool:
    try:
        return os.path.samestat(os.fstat(fd), os.stat(path))
    except FileNotFoundError:
        return False


# --- the directory -----------------------------------------------------------


@dataclass
class RunStats:
    """What one `repro.runner.run_tasks` call did; a manifest entry sums them."""

    episodes: int = 0  # asked for
    kept: int = 0  # found finished in verified part files
    ran: int = 0  # run by this invocation
    rejected_parts: list[str] = field(default_factory=list)  # "name: reason"
    workers: int = 0  # processes (local) or CPUs (Ray) actually used
    backend: str = "local"


def warn(message: str) -> None:
    """A one-line warning on stderr."""
    print(f"warning: {message}", file=sys.stderr, flush=True)


class RunDir:
    """An output directory opened for one invocation (a context manager).

    On entry: take the lock, check or write the identity, append a manifest
    entry ("running"). `add(stats)` sums what each run did; `note(**fields)`
    adds fields to the entry. On exit: the entry gets its end, wall time and
    status ("finished", "failed" with the error, "interrupted"), and the lock
    is released.
    """

    def __init__(
        self,
        path: str | Path,
        identity: dict,
        *,
        resume: bool,
        grow: bool = False,
        labels: Mapping[str, str] = OPTIONS,
        option: str = "--out",
        grow_hint: str = "--grow",
        on_warning: Callable[[str], None] = warn,
    ):
        self.path = Path(path)
        self.option = option  # the option that named the directory, for messages
        self.grow_hint = grow_hint
        self.identity = identity
        self.resume = resume or grow
        self.grow = grow
        self.labels = labels
        self.warn = on_warning
        self.entry: dict = {}
        self._manifest: dict = {"invocations": []}
        self._lock = DirLock(self.path / LOCK, str(self.path), option)
        self._started = 0.0

    def __enter__(self) -> RunDir:
        self.path.mkdir(parents=True, exist_ok=True)
        previous = self._lock.acquire()
        try:
            if previous:
                self.warn(
                    f"{self.path}: took over the lock of pid {previous.get('pid')} "
                    f"on {previous.get('host')} (that process is gone)"
                )
            resumed, grown, changes = self._check_identity()
            self._open_entry(previous, resumed, grown, changes)
        except BaseException:
            self._lock.release()
            raise
        return self

    def add(self, stats: RunStats) -> None:
        """Add one run's counts to this invocation's entry."""
        episodes = self.entry["episodes"]
        for key in ("asked", "kept", "ran"):
            attribute = "episodes" if key == "asked" else key
            episodes[key] += getattr(stats, attribute)
        self.entry["rejected_parts"] += stats.rejected_parts
        self.entry["workers"] = max(self.entry["workers"] or 0, stats.workers)
        self.entry["backend"] = stats.backend

    def note(self, **fields) -> None:
        """Record more about this invocation (e.g. episode errors, .rrd mode)."""
        self.entry.update(_plain(fields))

    def __exit__(self, kind, error, traceback) -> bool:
        status = "finished"
        if kind is not None:
            status = "interrupted" if issubclass(kind, KeyboardInterrupt) else "failed"
            if status == "failed":
                self.entry["error"] = f"{kind.__name__}: {error}".splitlines()[0]
        self.entry.update(
            status=status,
            ended=_now(),
            wall_time_s=round(time.monotonic() - self._started, 3),
        )
        self.entry["load_average"]["end"] = _load_average()
        try:
            files.write_json(self.path / MANIFEST, self._manifest)
        except OSError as problem:
            self.warn(f"{self.path / MANIFEST}: not updated ({problem.strerror})")
        finally:
            self._lock.release()
        return False

    def _check_identity(self) -> tuple[bool, dict, list[str]]:
        path = self.path / IDENTITY
        where = str(self.path)
        if not path.exists():
            if _holds_files(self.path):
                raise RunError(
                    f"{self.option}: {where} holds files but no {IDENTITY} (not a run "
                    "directory, or one of an older version); choose a new or "
                    "empty directory"
                )
            files.write_json(path, self.identity)
            return False, {}, []
        if not self.resume:
            raise RunError(
                f"{self.option}: {where} already holds a run; pass --resume to "
                "continue it or choose another directory"
            )
        try:
            recorded = json.loads(path.read_text())
        except (OSError, ValueError) as error:
            raise RunError(f"--resume: {path} is unreadable ({error})") from None
        problem = difference(
            recorded,
            self.identity,
            where=where,
            grow=self.grow,
            labels=self.labels,
            grow_hint=self.grow_hint,
        )
        if problem:
            raise RunError(problem)
        changes = version_changes(
            recorded.get("versions", {}), self.identity["versions"]
        )
        for change in changes:
            self.warn(f"{where}: resumed with another version: {change}")
        grown = growth(recorded, self.identity)
        if grown:
            files.write_json(
                path, {**self.identity, "versions": recorded.get("versions", {})}
            )
        return True, grown, changes

    def _open_entry(self, previous, resumed, grown, changes) -> None:
        path = self.path / MANIFEST
        if path.exists():
            try:
                manifest = json.loads(path.read_text())
            except ValueError:
                manifest = {}
            if not isinstance(manifest.get("invocations"), list):
                manifest = {"invocations": [], "earlier": manifest}
            self._manifest = manifest
        invocations = self._manifest["invocations"]
        if previous:
            for entry in reversed(invocations):
                if entry.get("status") == "running":
                    entry["status"] = "killed"  # its process is gone, lock left
                    break
        self._started = time.monotonic()
        self.entry = {
            "command": {"argv": sys.argv, "python": sys.executable},
            "cwd": os.getcwd(),
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": _now(),
            "ended": None,
            "wall_time_s": None,
            "status": "running",
            "resumed": resumed,
            "grown": grown or None,
            "version_changes": changes,
            "lock_taken_over_from": previous or None,
            "workers": None,
            "backend": None,
            "cpu_count": os.cpu_count(),
            "load_average": {"start": _load_average(), "end": None},
            "episodes": {"asked": 0, "kept": 0, "ran": 0},
            "rejected_parts": [],
        }
        invocations.append(self.entry)
        files.write_json(path, self._manifest)


def _holds_files(path: Path) -> bool:
    """Whether `path` holds anything but the lock, temporary files and empty
    directories (e.g. an `--rrd-dir` just created inside it)."""
    for entry in path.iterdir():
        if entry.name == LOCK or entry.name.startswith(".write-probe-"):
            continue
        if entry.name.startswith(".") and entry.name.endswith(".tmp"):
            continue
        if entry.is_dir() and not any(entry.iterdir()):
            continue
        return True
    return False


# --- helpers -----------------------------------------------------------------


def _canonical(data) -> bytes:
    return json.dumps(data, sort_keys=True, default=_jsonable).encode()


def _plain(data):
    """`data` as JSON would give it back (tuples as lists, keys sorted)."""
    return json.loads(_canonical(data))


def _jsonable(value):
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return value.tolist()
    if isinstance(value, complex):
        return [value.real, value.imag]
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    if hasattr(value, "__dataclass_fields__"):
        return asdict(value)
    return repr(value)  # an outside method's own parameter type: its repr


def _ints(*values) -> bool:
    return all(isinstance(v, int) and not isinstance(v, bool) for v in values)


def _collections(*values) -> bool:
    return all(isinstance(v, list | dict) for v in values)


def _changed_params(old, new) -> tuple[str, str] | None:
    """(name, 'other parameters (...)') for a method in both with other params."""
    if not (isinstance(old, dict) and isinstance(new, dict)):
        return None
    for name in old:
        if name in new and old[name] != new[name]:
            path, a, b = _first_difference(old[name], new[name])
            there, here = _short(a), _short(b)
            return name, f"other parameters ({path}: {there} there, {here} here)"
    return None


def _names(values) -> str:
    return ", ".join(values) if values else "none"


def _first_difference(old, new, prefix: str = "") -> tuple[str, object, object]:
    """(dotted path, old value, new value) of the first difference of two dicts."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in dict.fromkeys([*old, *new]):
            if old.get(key) != new.get(key):
                return _first_difference(old.get(key), new.get(key), f"{prefix}{key}.")
    return prefix.rstrip(".") or "value", old, new


def _short(value, limit: int = 60) -> str:
    text = json.dumps(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _git_commit() -> str | None:
    try:
        result = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            cwd=Path(__file__).parent,
            check=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return result.stdout.strip() or None


def _load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages."""
    return [round(value, 2) for value in os.getloadavg()]


def _now() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
