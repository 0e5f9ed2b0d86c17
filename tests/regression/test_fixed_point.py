"""The default protocol's episodes table is unchanged, row for row (fixed_point.py)."""

from __future__ import annotations

import math

import pyarrow.parquet as pq
import pytest
from fixed_point import PATH, differences, run


def test_the_default_protocol_reproduces_the_committed_table(tmp_path):
    found = differences(pq.read_table(PATH), run(tmp_path))
    assert found == [], "\n".join(found[:20])


@pytest.mark.slow
def test_the_fast_engine_reproduces_the_committed_table(tmp_path):
    found = differences(pq.read_table(PATH), run(tmp_path, engine="fast"))
    assert found == [], "\n".join(found[:20])


def test_the_comparison_sees_a_changed_cell_and_treats_nan_as_equal():
    """A change above `FLOAT_REL_TOL` is seen, one CPU's last-bit change is not."""
    table = pq.read_table(PATH)
    assert differences(table, table) == []
    headway = table.column("headway_m").to_pylist()
    headway[0] = headway[0] + 1e-9
    changed = table.set_column(
        table.column_names.index("headway_m"), "headway_m", [headway]
    )
    assert differences(table, changed) == [
        f"row 0 headway_m: {table['headway_m'][0].as_py()!r} != {headway[0]!r}"
    ]
    headway[0] = math.nextafter(table["headway_m"][0].as_py(), math.inf)
    last_bit = table.set_column(
        table.column_names.index("headway_m"), "headway_m", [headway]
    )
    assert differences(table, last_bit) == []
    outcomes = table.column("outcome").to_pylist()
    outcomes[1] = "failure" if outcomes[1] != "failure" else "success"
    relabelled = table.set_column(
        table.column_names.index("outcome"), "outcome", [outcomes]
    )
    assert [d.split(":")[0] for d in differences(table, relabelled)] == [
        "row 1 outcome"
    ]
