"""The README is true: its extras table is rendered from `pyproject.toml` and
`repro/extras.py`, and every command of its `bash` blocks runs.

The commands run in order in one temporary directory at the tiny sizes of
`TINY`; `SKIP` names each command that is not run, with the reason.
"""

import importlib.metadata
import importlib.util
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement

from repro.extras import EXTRAS, NEEDS

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]

USES = {  # how the table names each use of `repro.extras.NEEDS`
    "qgame": "`qgame`, as a library or `python -m qgame`",
    "run": "`python -m repro run`, `calibrate`, `methods`, `protocols`",
    "recordings": "`.rrd` recordings (`run`, `reproduce` without `--rrd none`), `show`",
    "sweep": "`python -m repro sweep` (with `rerun`: its `sweep.rrd`)",
    "reproduce": "`python -m repro reproduce` (`rerun` not with `--rrd none`)",
    "ray": "`--backend ray`",
}
TABLE_START = "<!-- extras table:"
TABLE_END = "<!-- end of the extras table -->"

SKIP = {  # the start of a command -> why the doc test does not run it
    "pip install nox && nox -s reproduce": "the full reproduction: tens of minutes",
    "nox -s reproduce -- --quick": "builds an environment and runs minutes of "
    "episodes; `python -m repro reproduce --quick` below is that run here",
    "nox -s lint tests": "every check of CI (.ci/run), this test among them",
    "rerun ": "opens the Rerun viewer: needs a display",
    "nox -s bench": "builds an environment and runs minutes of benchmark rounds",
    "/usr/bin/time -v python -m repro reproduce": "a reproduction of tens of "
    "thousands of episodes; `python -m repro reproduce --quick` is run instead",
}
TINY = (  # (pattern, replacement): the sizes the commands run at here
    (r"--episodes \d+", "--episodes 6"),
    (
        r"reproduce --quick",
        "reproduce --quick --episodes 2 --calibration-episodes 2 "
        "--robustness-episodes 0",
    ),
)


def _names(extra: str) -> list[str]:
    """The distribution names an extra of pyproject.toml brings, in its order."""
    found: list[str] = []
    for line in PYPROJECT["optional-dependencies"][extra]:
        requirement = Requirement(line)
        if requirement.name == PYPROJECT["name"]:  # `all` names the other extras
            for inner in re.search(r"\[(.*)\]", line)[1].split(","):  # in order
                found += _names(inner.strip())
        else:
            found.append(requirement.name)
    return list(dict.fromkeys(found))


def _install(extras: tuple[str, ...]) -> str:
    return (
        f"`pip install -e '.[{','.join(extras)}]'`"
        if extras
        else ("`pip install -e .`")
    )


def extras_table() -> str:
    """The README's extras table, from `NEEDS` and pyproject.toml."""
    base = [Requirement(line).name for line in PYPROJECT["dependencies"]]
    rows = ["| to use | install | what it brings |", "|---|---|---|"]
    for use, extras in NEEDS.items():
        brings = list(dict.fromkeys(base + [n for e in extras for n in _names(e)]))
        rows.append(f"| {USES[use]} | {_install(extras)} | {', '.join(brings)} |")
    everything = ", ".join(dict.fromkeys(base + _names("all")))
    rows.append(f"| everything | {_install(('all',))} | {everything} |")
    return "\n".join(rows)


def test_the_extras_table_is_rendered_from_pyproject_and_the_code():
    text = README.read_text()
    start = text.index("\n", text.index(TABLE_START)) + 1
    assert text[start : text.index(TABLE_END)].strip() == extras_table()
    assert USES.keys() == NEEDS.keys()


def test_every_extra_named_in_the_code_is_one_of_pyproject():
    declared = PYPROJECT["optional-dependencies"]
    for use, extras in NEEDS.items():
        assert set(extras) <= declared.keys(), use
    assert set(EXTRAS.values()) <= declared.keys()


def test_each_module_comes_from_a_package_of_its_extra():
    """Checked for every module installed here (its distribution is known)."""
    distributions = importlib.metadata.packages_distributions()
    checked = 0
    for module, extra in EXTRAS.items():
        if importlib.util.find_spec(module) is None:
            continue
        names = {n.lower() for n in _names(extra)}
        assert {d.lower() for d in distributions[module]} & names, (module, extra)
        checked += 1
    assert checked >= 5  # the tests' environment has sim, rerun, plots, analysis


# --- the commands --------------------------------------------------------------


def readme_commands() -> list[str]:
    """Every command of the README's `bash` blocks, continuation lines joined."""
    blocks = re.findall(r"^```bash\n(.*?)^```", README.read_text(), re.M | re.S)
    commands = []
    for block in blocks:
        for command in block.replace("\\\n", " ").splitlines():
            if command.strip() and not command.lstrip().startswith("#"):
                commands.append(" ".join(command.split()))
    return commands


def _skipped(command: str) -> str | None:
    return next((why for start, why in SKIP.items() if command.startswith(start)), None)


def _tiny(command: str) -> str:
    for pattern, replacement in TINY:
        command = re.sub(pattern, replacement, command)
    return command


COMMANDS = readme_commands()


@pytest.fixture(scope="module")
def ran(tmp_path_factory) -> dict:
    """Run every command not skipped, in order, in one new directory."""
    where = tmp_path_factory.mktemp("readme")
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env["PATH"]])
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    results = {}
    for command in COMMANDS:
        if _skipped(command) is None:
            results[command] = subprocess.run(
                ["bash", "-c", _tiny(command)],
                cwd=where,
                env=env,
                capture_output=True,
                text=True,
                stdin=subprocess.DEVNULL,
            )
    return results


@pytest.mark.parametrize("command", COMMANDS)
def test_every_readme_command_runs(ran, command):
    why = _skipped(command)
    if why:
        pytest.skip(f"not run: {why}")
    done = ran[command]
    assert done.returncode == 0, f"{_tiny(command)}\n{done.stderr[-2000:]}"
    assert "Traceback" not in done.stderr


def test_the_skip_list_and_the_sizes_are_in_use():
    """No reason is kept for a command the README no longer has, and every
    size rule still changes a command."""
    for start in SKIP:
        assert any(c.startswith(start) for c in COMMANDS), start
    for pattern, _ in TINY:
        assert any(re.search(pattern, c) for c in COMMANDS), pattern
    assert sum(_skipped(c) is None for c in COMMANDS) >= 5
