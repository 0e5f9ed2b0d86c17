"""The optional extras: which one provides each module the commands import, and
which ones each command needs.

`pip install -e .` installs `qgame` alone (numpy); `python -m repro` needs the
`sim` extra (statsmodels among it: every summary's Wilson interval), a
reproduction also `rerun`, `plots` and `analysis` (scipy, statsmodels: the
claims), `--backend ray` the `ray` extra. A missing one is named in one line
(exit status 2), never a traceback; `require` finds it before any work starts.
The README's extras table is rendered from `NEEDS` and `pyproject.toml`
(`tests/environment/test_readme.py`).
"""

from __future__ import annotations

EXTRAS = {
    "pyarrow": "sim",
    "highway_env": "sim",
    "gymnasium": "sim",
    "tqdm": "sim",
    "statsmodels": "sim",
    "numba": "sim",
    "scipy": "analysis",
    "rerun": "rerun",
    "matplotlib": "plots",
    "ray": "ray",
}

NEEDS = {
    "qgame": (),  # the library and python -m qgame: numpy only
    "run": ("sim",),  # and calibrate, methods, protocols
    "recordings": ("sim", "rerun"),  # run or reproduce without --rrd none; show
    "sweep": ("sim", "plots"),  # rerun besides writes sweep.rrd and figures.rrd
    "reproduce": ("sim", "rerun", "plots", "analysis"),  # rerun unless --rrd none
    "ray": ("sim", "ray"),  # --backend ray
}
"""The extras each use of the project needs."""

RECORDING_EXTRAS = ("rerun",)
"""The extras that only recordings need (`--rrd none` does without them)."""


def install_hint(error: ModuleNotFoundError) -> str | None:
    """'X is not installed; ...: pip install ...' if `error` is a missing extra."""
    module = (error.name or "").split(".")[0]
    extra = EXTRAS.get(module)
    if extra is None:
        return None
    return (
        f"{module} is not installed; python -m repro needs the '{extra}' extra: "
        f"pip install -e '.[{extra}]' (or '.[all]' for every command)"
    )


def require(*extras: str) -> None:
    """Raise ModuleNotFoundError (which `install_hint` names) for the first
    module of `extras` that is not installed: call it before any work starts."""
    import importlib.util

    for module, extra in EXTRAS.items():
        if extra in extras and importlib.util.find_spec(module) is None:
            raise ModuleNotFoundError(f"No module named {module!r}", name=module)


def require_for(use: str, *, recordings: bool = True) -> None:
    """`require` the extras of `NEEDS[use]`; without `recordings`, not those
    that only recordings need."""
    skipped = () if recordings else RECORDING_EXTRAS
    require(*(extra for extra in NEEDS[use] if extra not in skipped))
