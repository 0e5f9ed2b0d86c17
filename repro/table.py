"""The episodes table: one row per episode, fixed Arrow schema."""

from __future__ import annotations

import typing
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from .episode import EpisodeResult

_ARROW_TYPES = {
    int: pa.int64(),
    float: pa.float64(),
    str: pa.string(),
    bool: pa.bool_(),
}
SCHEMA = pa.schema(
    [
        pa.field(name, _ARROW_TYPES[hint])
        for name, hint in typing.get_type_hints(EpisodeResult).items()
    ]
)
KEY = ("scenario", "method", "iv_policy", "episode")
"""The columns that identify an episode within a run."""


def to_table(rows: list[EpisodeResult]) -> pa.Table:
    """Rows as an Arrow table with the fixed schema."""
    columns = {name: [getattr(row, name) for row in rows] for name in SCHEMA.names}
    return pa.table(columns, schema=SCHEMA)


def read_parts(parts_dir: Path) -> pa.Table:
    """Every complete part file in `parts_dir`, concatenated (empty table if none)."""
    files = sorted(parts_dir.glob("part-*.parquet"))
    if not files:
        return SCHEMA.empty_table()
    return pa.concat_tables([pq.read_table(f, schema=SCHEMA) for f in files])


def sort_rows(table: pa.Table) -> pa.Table:
    """Rows in key order, so equal runs give byte-equal tables."""
    return table.sort_by([(name, "ascending") for name in KEY])
