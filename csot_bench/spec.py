"""The episode spec: a frozen, JSON-serialisable description that rebuilds one episode bit for bit.

An env draws a spec from its split's pools with its own `np_random` (`csot_bench.episodes.sampler`), builds the
MuJoCo model from the spec's geometry (`ObjectSpec.build_key`) and applies everything else in place.
`EpisodeSpec.from_dict` (so every list loaded and every `reset(options={"episode": ...})`) first checks every
field with `validate`, which raises ValueError naming the field path, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

from csot_bench import spec_check as check
from csot_bench.factors import pools
from csot_bench.suites import Suite, get_suite, suite_names

SPEC_VERSION = "csot-episode-v0"
ROLES = ("target", "reference", "distractor")
WORKSPACE = ((-0.2, 0.16), (-0.32, 0.32))
"""Table region (x, y) every object centre and goal stays in: reachable with the gripper pointing down."""
LANDMARKS = ((-0.22, 0.2), (-0.38, 0.38))
"""Table region a push's reference object may stand in (it is never grasped)."""
SIZE_RATIO = (0.5, 2.0)
"""Range of an object's shape parameters relative to its category's in the pools."""
SCALE_LIMITS = (0.5, 1.5)
"""Range of any object's uniform scale (the target's lies in the pools' SCALE_RANGES)."""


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
    def from_dict(cls, data: dict[str, Any] | str) -> EpisodeSpec:
        """Rebuild a spec from `to_dict` output (or its JSON) after `validate`; ValueError names the bad field."""
        if isinstance(data, str):
            try:
                data = json.loads(data)
            except json.JSONDecodeError as exc:
                raise ValueError(f"episode spec is not valid JSON: {exc}") from exc
        if not isinstance(data, dict):
            raise ValueError(f"an episode spec is a dict, got {type(data).__name__}")
        if data.get("version", SPEC_VERSION) != SPEC_VERSION:
            raise ValueError(f"episode spec version {data.get('version')!r} is not {SPEC_VERSION!r}")
        validate(data)
        objects = tuple(
            ObjectSpec(**{**obj, "size": tuple(obj["size"]), "rgb": tuple(obj["rgb"]), "xy": tuple(obj["xy"])})
            for obj in data["objects"]
        )
        return cls(**{**data, "objects": objects, "scene": SceneSpec(**data["scene"])})

    @classmethod
    def from_json(cls, text: str) -> EpisodeSpec:
        return cls.from_dict(text)

    def validate(self) -> EpisodeSpec:
        """This spec after `validate` of its dict (for specs built in code); ValueError names the bad field."""
        validate(self.to_dict())
        return self


def _names(cls) -> tuple[list[str], list[str]]:
    fs = dataclasses.fields(cls)
    return [f.name for f in fs], [f.name for f in fs if f.default is not dataclasses.MISSING]


def check_episode_head(data: dict[str, Any], external: bool) -> Suite:
    """Check the fields every episode has, core or external: `suite` (of that kind), `split`, `level` (0 for
    train) and `task` (one of the suite's for that split and level); returns the suite."""
    check.choice("suite", data["suite"], suite_names(external=external))
    check.choice("split", data["split"], pools.SPLITS)
    if data["split"] == "train":
        check.integer("level", data["level"], 0, 0)
    else:
        check.choice("level", data["level"], pools.LEVELS)
    suite = get_suite(data["suite"])
    check.choice("task", data["task"], suite.tasks(data["split"], data["level"]))
    return suite


def validate(data: dict[str, Any]) -> None:
    """Check every field of an episode spec's dict against its pool and range (`csot_bench.factors.pools`, the
    suite table, the table regions above); raise ValueError naming the field path (`objects[1].size[2]`), the
    value and what is allowed. Task-specific rules (the task's relations and reference) are checked by
    `check_task` where the task table is at hand."""
    check.fields("", data, *_names(EpisodeSpec))
    suite = check_episode_head(data, external=False)
    relations = [None, *pools.SPATIAL_RELATIONS, *pools.RECEPTACLE_POOLS]
    check.choice("relation", data["relation"], relations)
    check.text("instruction", data["instruction"])
    check.integer("seed", data["seed"], 0)
    check.integer("max_steps", data["max_steps"], 1, suite.max_episode_steps)
    _validate_objects(data["objects"], data["relation"])
    validate_scene(data["scene"])


def _validate_objects(objects: Any, relation: str | None) -> None:
    """Object 0 is the target, object 1 the reference when `relation` is set, distractors follow."""
    most = max(hi for _, hi in pools.DISTRACTOR_COUNT.values())
    has_reference = relation is not None
    if not isinstance(objects, (list, tuple)) or not 1 + has_reference <= len(objects) <= 1 + has_reference + most:
        check.fail(
            "objects",
            objects,
            f"a list of the target{', the reference' if has_reference else ''} and 0-{most} distractors",
        )
    names, _ = _names(ObjectSpec)
    for i, obj in enumerate(objects):
        path = f"objects[{i}]"
        check.fields(path, obj, names)
        role = "target" if i == 0 else ("reference" if i == 1 and has_reference else "distractor")
        check.choice(f"{path}.role", obj["role"], [role])
        _validate_object(path, obj)


def _validate_object(path: str, obj: dict[str, Any]) -> None:
    role = obj["role"]
    if role == "distractor":
        table, colors = pools.DISTRACTORS, pools.DISTRACTOR_RGB
    elif role == "reference":
        table, colors = {**pools.OBJECT_CATEGORIES, **pools.RECEPTACLES}, pools.COLORS
    else:
        table, colors = pools.OBJECT_CATEGORIES, pools.COLORS
    check.choice(f"{path}.category", obj["category"], table)
    category = table[obj["category"]]
    check.choice(f"{path}.shape", obj["shape"], [category.shape])
    check.vector(f"{path}.size", obj["size"], len(category.size))
    lo, hi = SIZE_RATIO
    for k, base in enumerate(category.size):
        check.real(f"{path}.size[{k}]", obj["size"][k], lo * base, hi * base, f"x{lo}-x{hi} the category's size")
    if role == "target":
        check.real(f"{path}.scale", obj["scale"], *check.hull(pools.SCALE_RANGES), "the pools' scale bands")
    else:
        check.real(f"{path}.scale", obj["scale"], *SCALE_LIMITS)
    check.choice(f"{path}.color", obj["color"], colors)
    check.vector(f"{path}.rgb", obj["rgb"], 3)
    for k in range(3):
        check.real(f"{path}.rgb[{k}]", obj["rgb"][k], 0.0, 1.0)
    check.choice(f"{path}.material", obj["material"], pools.MATERIALS)
    box, what = (LANDMARKS, "the landmark region") if role == "reference" else (WORKSPACE, "the workspace")
    check.in_box(f"{path}.xy", obj["xy"], box, what)
    check.real(f"{path}.yaw", obj["yaw"], -math.pi, math.pi)


def validate_scene(scene: Any, extra: tuple[str, ...] = ()) -> None:
    """Check the `SceneSpec` fields of `scene` (a dict that may also hold the optional fields `extra`)."""
    names, _ = _names(SceneSpec)
    check.fields("scene", scene, [*names, *extra], extra)
    for name in names:
        path, (group, _, factor) = f"scene.{name}", name.partition("_")
        if factor == "texture":
            check.choice(path, scene[name], [t for split in pools.TEXTURES[group].values() for t in split])
        else:
            table = {"light": pools.LIGHT, "camera": pools.CAMERA}[group][factor]
            check.real(path, scene[name], *check.hull(table), f"the pools' {group} {factor} bands")


def check_task(episode: EpisodeSpec, task) -> None:
    """Raise ValueError unless the episode fits `task` (a `csot_bench.tasks.Task`): one of its relations, and a
    reference object exactly when the task has one."""
    check.choice("relation", episode.relation, list(task.relations))
    has_reference = len(episode.objects) > 1 and episode.objects[1].role == "reference"
    if has_reference != (task.reference is not None):
        role = episode.objects[1].role if len(episode.objects) > 1 else None
        check.fail("objects[1].role", role, f"{'a' if task.reference else 'no'} reference for task {task.name!r}")
