"""The optional extra that provides each module the commands import, for hints.

`pip install -e .` installs `qgame` alone (numpy); `python -m repro` needs the
`sim` extra, a reproduction also `rerun` and `plots`, `--backend ray` the
`ray` extra. A missing one is named in one line (exit status 2), never a
traceback.
"""

from __future__ import annotations

EXTRAS = {
    "pyarrow": "sim",
    "highway_env": "sim",
    "gymnasium": "sim",
    "tqdm": "sim",
    "rerun": "rerun",
    "matplotlib": "plots",
    "ray": "ray",
}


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
