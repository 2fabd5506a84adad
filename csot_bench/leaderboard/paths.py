"""Where the leaderboard files are: `leaderboards/` at the repository root (or $CSOT_LEADERBOARD_DIR)."""

from __future__ import annotations

import os

_REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def leaderboard_dir() -> str:
    return os.environ.get("CSOT_LEADERBOARD_DIR", os.path.join(_REPO, "leaderboards"))


def schema_path() -> str:
    return os.path.join(leaderboard_dir(), "schema.json")
