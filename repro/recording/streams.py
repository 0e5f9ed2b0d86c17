"""What every recording shares: ids, timelines, one stream per file, atomic writes."""

from __future__ import annotations

import uuid
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import rerun as rr

from .. import files

APPLICATION_ID = "qgame-driving"
NAMESPACE = uuid.UUID("5b0c6d0e-3f57-4d0a-9d55-0f4f1c2a7e11")  # of recording ids
TIMELINE = "sim_time"
STEP_TIMELINE = "step"


class RecordingError(OSError):
    """An `.rrd` that could not be written; the message names the path."""


def open_stream(rid: str) -> rr.RecordingStream:
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=rid, send_properties=False)
    rec.set_log_time_enabled(False)
    return rec


def write_recording(path: Path, rec: rr.RecordingStream, write, blueprint) -> Path:
    """Stream `write()`'s data into `path` atomically (`repro.files`)."""

    def stream(tmp: Path) -> None:
        with rec:
            rec.save(tmp, default_blueprint=blueprint)
            write()

    try:
        return files.write_atomic(path, stream)
    except (OSError, RuntimeError) as error:  # the file sink raises RuntimeError
        reason = getattr(error, "strerror", None) or str(error).splitlines()[0]
        raise RecordingError(
            f"cannot write recording {str(path)!r}: {reason}"
        ) from None


def flatten(tree: Mapping, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in tree.items():
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = plain(value)
    return out


def plain(value: object) -> object:
    if value is None:
        return "none"
    if isinstance(value, tuple | list):
        return [float(v) for v in value] if all(map(is_number, value)) else str(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def is_number(value: object) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool)
