"""The one error of sweep files and values."""

from __future__ import annotations

from repro.config import ConfigError


class SweepError(ConfigError):
    """A sweep file or value that is not allowed."""
