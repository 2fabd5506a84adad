"""The external-suite episode spec: (suite, task, native seed, scene factors), JSON round trip, rebuilt bit for bit.

Unlike the core `EpisodeSpec` the objects and their placements are the simulator's own: they follow from
`native_seed`, which seeds the simulator's own generator for its reset (Meta-World's `seeded_rand_vec`,
Gymnasium-Robotics' `np_random`). The scene factors, distractor placements included, are CSOT's.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from csot_bench import spec_check as check
from csot_bench.external.scene_factors import DistractorSpec, SceneFactors
from csot_bench.factors import pools
from csot_bench.spec import check_episode_head, validate_scene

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
        """From `to_dict` output or its JSON after `validate`; ValueError names a wrong version or the bad field."""
        if isinstance(data, ExternalEpisode):
            validate(data.to_dict())
            return data
        if isinstance(data, str):
            try:
                data = json.loads(data)
            except json.JSONDecodeError as exc:
                raise ValueError(f"external episode spec is not valid JSON: {exc}") from exc
        if not isinstance(data, dict):
            raise ValueError(f"an external episode spec is a dict, got {type(data).__name__}")
        if data.get("version", EXTERNAL_SPEC_VERSION) != EXTERNAL_SPEC_VERSION:
            raise ValueError(f"episode spec version {data.get('version')!r} is not {EXTERNAL_SPEC_VERSION!r}")
        validate(data)
        return cls(**{**data, "scene": SceneFactors.from_dict(data["scene"])})

    def factors(self) -> dict[str, Any]:
        """Flat factor values (for per-factor breakdowns of results)."""
        out = self.scene.flat()
        out["task"] = self.task
        return out


def validate(data: dict[str, Any]) -> None:
    """Check every field of an external episode's dict against its pool and range, as the core spec's `validate`
    does; raise ValueError naming the field path (`scene.distractors[0].rgb[1]`), the value and what is allowed.
    Distractor positions are in the simulator's own frame: they are only checked to be finite here."""
    check.fields("", data, [f.name for f in fields(ExternalEpisode)], ["version"])
    suite = check_episode_head(data, external=True)
    check.text("instruction", data["instruction"])
    check.integer("native_seed", data["native_seed"], 0, 2**31 - 1)
    check.integer("seed", data["seed"], -1)
    check.integer("max_steps", data["max_steps"], 1, suite.max_episode_steps)
    scene = data["scene"]
    validate_scene(scene, extra=("distractors",))
    distractors = scene.get("distractors", ())
    most = max(hi for _, hi in pools.DISTRACTOR_COUNT.values())
    if not isinstance(distractors, (list, tuple)) or len(distractors) > most:
        check.fail("scene.distractors", distractors, f"a list of at most {most} distractors")
    for i, d in enumerate(distractors):
        path = f"scene.distractors[{i}]"
        check.fields(path, d, [f.name for f in fields(DistractorSpec)])
        check.choice(f"{path}.category", d["category"], pools.DISTRACTORS)
        check.choice(f"{path}.color", d["color"], pools.DISTRACTOR_RGB)
        check.vector(f"{path}.rgb", d["rgb"], 3)
        for k in range(3):
            check.real(f"{path}.rgb[{k}]", d["rgb"][k], 0.0, 1.0)
        check.vector(f"{path}.xy", d["xy"], 2)
        for k in range(2):
            check.real(f"{path}.xy[{k}]", d["xy"][k])
        check.real(f"{path}.yaw", d["yaw"], -math.pi, math.pi)
