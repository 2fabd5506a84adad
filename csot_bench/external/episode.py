"""The external-suite episode spec: (suite, task, native seed, scene factors), JSON round trip, rebuilt bit for bit.

Unlike the core `EpisodeSpec` the objects and their placements are the simulator's own: they follow from
`native_seed`, which seeds the simulator's own generator for its reset (Meta-World's `seeded_rand_vec`,
Gymnasium-Robotics' `np_random`). The scene factors, distractor placements included, are CSOT's.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any

from csot_bench.external.scene_factors import SceneFactors

EXTERNAL_SPEC_VERSION = "csot-external-episode-v0"


@dataclass(frozen=True)
class ExternalEpisode:
    suite: str
    """`metaworld-scene` or `fetch-scene`."""
    split: str
    level: int
    """0 for train, 1-3 for test."""
    task: str
    instruction: str
    native_seed: int
    """Seed of the simulator's own reset generator (object and goal positions)."""
    scene: SceneFactors
    seed: int
    """The seed the episode was drawn with (informational)."""
    max_steps: int
    version: str = EXTERNAL_SPEC_VERSION

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["scene"] = self.scene.to_dict()
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data) -> ExternalEpisode:
        """From `to_dict` output or its JSON; ValueError names a wrong version or missing/extra fields."""
        if isinstance(data, ExternalEpisode):
            return data
        if isinstance(data, str):
            data = json.loads(data)
        if not isinstance(data, dict):
            raise ValueError(f"an external episode spec is a dict, got {type(data).__name__}")
        if data.get("version", EXTERNAL_SPEC_VERSION) != EXTERNAL_SPEC_VERSION:
            raise ValueError(f"episode spec version {data.get('version')!r} is not {EXTERNAL_SPEC_VERSION!r}")
        fields = set(cls.__dataclass_fields__)
        missing = {f for f in fields if f != "version"} - set(data)
        extra = set(data) - fields
        if missing or extra:
            raise ValueError(f"ExternalEpisode: missing fields {sorted(missing)}, unknown fields {sorted(extra)}")
        return cls(**{**data, "scene": SceneFactors.from_dict(data["scene"])})

    def factors(self) -> dict[str, Any]:
        """Flat factor values (for per-factor breakdowns of results)."""
        out = self.scene.flat()
        out["task"] = self.task
        return out
