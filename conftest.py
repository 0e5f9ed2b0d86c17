"""Test configuration shared by the whole suite.

Hypothesis runs under the `ci` profile unless HYPOTHESIS_PROFILE names another:
no per-example deadline (a busy 2-core machine once made a 200 ms deadline
fail) and derandomised examples, so a run cannot flake on load or luck.
"""

import os
import tempfile

import pytest
from hypothesis import settings

settings.register_profile("ci", deadline=None, derandomize=True, print_blob=True)
settings.register_profile("explore", deadline=None, max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def full_disk(monkeypatch):
    """Make every temporary file `repro.files` writes a link to /dev/full."""
    if not os.path.exists("/dev/full"):
        pytest.skip("needs /dev/full")
    real_mkstemp = tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        handle, name = real_mkstemp(*args, **kwargs)
        os.close(handle)
        os.unlink(name)
        os.symlink("/dev/full", name)
        return os.open(name, os.O_WRONLY), name

    monkeypatch.setattr("repro.files.tempfile.mkstemp", mkstemp)
