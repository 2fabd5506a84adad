"""The episode spec: a frozen, JSON-serialisable description that rebuilds one episode bit for bit.

An env draws a spec from its split's pools with its own `np_random` (`csot_bench.episodes.sampler`), builds the
MuJoCo model from the spec's geometry (`ObjectSpec.build_key`) and applies everything else in place.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

SPEC_VERSION = "csot-episode-v0"
ROLES = ("target", "reference", "distractor")


@dataclass(frozen=True)
class ObjectSpec:
    """One object of an episode."""

    role: str
    """`target` (the object acted on), `reference` (receptacle, base or landmark of the relation) or `distractor`."""
    category: str
    """Category name (a key of the pools' OBJECT_CATEGORIES, RECEPTACLES or DISTRACTORS)."""
    shape: str
    """Resolved shape of the category (see `csot_bench.factors.pools.Category.shape`)."""
    size: tuple[float, ...]
    """Resolved shape parameters at scale 1."""
    scale: float
    """Uniform size scale."""
    color: str
    """Colour name used by the instruction."""
    rgb: tuple[float, float, float]
    material: str
    """Surface material name (`matte`, `plastic`, `glossy`, `metallic`)."""
    xy: tuple[float, float]
    """Initial position of the object's centre on the table (m)."""
    yaw: float
    """Initial rotation about the vertical axis (rad)."""

    def build_key(self) -> tuple:
        """What of this object needs a model recompile when it changes (everything else changes in place)."""
        return (self.role, self.shape, self.size, self.scale)


@dataclass(frozen=True)
class SceneSpec:
    """Scene-axis factor values of an episode."""

    table_texture: str
    floor_texture: str
    wall_texture: str
    light_azimuth: float
    """Key light direction azimuth (deg)."""
    light_elevation: float
    """Key light elevation above the table (deg)."""
    light_intensity: float
    light_tint: float
    """Colour shift of the key light: positive warm, negative cool."""
    camera_azimuth: float
    """Third-person camera azimuth about the look-at point (deg, 0 = facing the robot)."""
    camera_elevation: float
    camera_distance: float


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything that defines one episode; `to_dict` / `from_dict` round-trip it through JSON exactly."""

    suite: str
    split: str
    level: int
    task: str
    relation: str | None
    """Goal relation of the instruction (`on`, `inside`, `left of`, ...), None for reach and lift."""
    instruction: str
    objects: tuple[ObjectSpec, ...]
    scene: SceneSpec
    seed: int
    """The seed this episode was drawn with (informational: the spec alone rebuilds it)."""
    max_steps: int
    version: str = SPEC_VERSION

    def object(self, role: str) -> ObjectSpec:
        """The first object with `role`."""
        for obj in self.objects:
            if obj.role == role:
                return obj
        raise KeyError(f"episode has no {role} object")

    def build_key(self) -> tuple:
        return tuple(obj.build_key() for obj in self.objects)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EpisodeSpec:
        """Rebuild a spec from `to_dict` output (or its JSON); raises ValueError naming a missing or extra field."""
        if isinstance(data, str):
            try:
                data = json.loads(data)
            except json.JSONDecodeError as exc:
                raise ValueError(f"episode spec is not valid JSON: {exc}") from exc
        if not isinstance(data, dict):
            raise ValueError(f"an episode spec is a dict, got {type(data).__name__}")
        if data.get("version", SPEC_VERSION) != SPEC_VERSION:
            raise ValueError(f"episode spec version {data.get('version')!r} is not {SPEC_VERSION!r}")
        _check_fields(cls, data)
        scene = data["scene"]
        _check_fields(SceneSpec, scene)
        objects = []
        for obj in data["objects"]:
            _check_fields(ObjectSpec, obj)
            if obj["role"] not in ROLES:
                raise ValueError(f"object role {obj['role']!r} is not one of {ROLES}")
            objects.append(
                ObjectSpec(**{**obj, "size": tuple(obj["size"]), "rgb": tuple(obj["rgb"]), "xy": tuple(obj["xy"])})
            )
        return cls(**{**data, "objects": tuple(objects), "scene": SceneSpec(**scene)})


def _check_fields(cls, data: dict) -> None:
    fields = {f.name for f in dataclasses.fields(cls)}
    required = {f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING}
    missing, extra = required - set(data), set(data) - fields
    if missing or extra:
        raise ValueError(f"{cls.__name__}: missing fields {sorted(missing)}, unknown fields {sorted(extra)}")
