"""The activity tests' shared fixture: fixture work dirs made once per test module."""

from __future__ import annotations

import pytest

from activity_worlds import lazy_works


@pytest.fixture(scope="module")
def works(tmp_path_factory):
    """Fixture name -> a work dir with areas and a scene graph (made on first use)."""
    return lazy_works(tmp_path_factory.mktemp("fx"))
