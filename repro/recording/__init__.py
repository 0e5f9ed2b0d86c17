"""Rerun recordings of episodes and runs, written to `.rrd` files for audit.

One episode gives one `.rrd` (`record_episode`): the road drawn from the
scenario's highway-env network, the config, method parameters and seed as
recording properties, and on the `sim_time` and `step` timelines the two
vehicles as oriented boxes, their speeds and accelerations, the EV-IV
distance, the decision distribution at each decision and the episode's events.
A run gives one more `.rrd` (`record_run`) with its summary metrics per method.
Each file is written through rerun-sdk's file sink by its own
`RecordingStream` into a temporary name and then renamed, so a failed write
never leaves a partial file or replaces an existing one. Layout and entity
paths: `docs/recording.md`.
"""

from .episode import (
    RRD_MODES,
    EpisodeRecorder,
    episode_blueprint,
    episode_rrd_path,
    record_episode,
    recording_id,
)
from .road import OBSTACLE_COLOUR, box_outlines, road_lines
from .run import record_run
from .streams import APPLICATION_ID, NAMESPACE, RecordingError

__all__ = [
    "APPLICATION_ID",
    "NAMESPACE",
    "OBSTACLE_COLOUR",
    "RRD_MODES",
    "EpisodeRecorder",
    "RecordingError",
    "box_outlines",
    "episode_blueprint",
    "episode_rrd_path",
    "record_episode",
    "record_run",
    "recording_id",
    "road_lines",
]
