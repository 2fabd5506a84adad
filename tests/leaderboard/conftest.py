"""Fixtures of the leaderboard tests."""

from __future__ import annotations

import copy

import pytest
from leaderboard_helpers import make_submission


@pytest.fixture(scope="session")
def _valid() -> dict:
    return make_submission()


@pytest.fixture
def valid(_valid) -> dict:
    return copy.deepcopy(_valid)
