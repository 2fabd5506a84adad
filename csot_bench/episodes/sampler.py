"""Drawing episode specs from a suite's split: a pure function of the env's `np_random`.

A suite shifts its own axis at test time and keeps the others at their train pools; `compound` shifts all three.
Train splits of every suite are the same fine-tuning distribution, which excludes every held-out combination.
"""

from __future__ import annotations

import numpy as np

from csot_bench.factors import pools
from csot_bench.sim.shapes import footprint
from csot_bench.spec import EpisodeSpec, ObjectSpec, SceneSpec
from csot_bench.suites import get_suite
from csot_bench.tasks import TASKS
from csot_bench.tasks.base import RELATION_DIRECTIONS, relation_holds_xy

WORKSPACE = ((-0.2, 0.16), (-0.32, 0.32))
"""Table region (x, y) every object centre and goal stays in: reachable with the gripper pointing down."""
REACH = ((-0.25, 0.23), (-0.33, 0.33))
"""Table region the gripper can reach pointing down (where an expert's push starts)."""
LANDMARKS = ((-0.22, 0.2), (-0.38, 0.38))
"""Table region a push's reference object may stand in (it is never grasped)."""
CLEARANCE = 0.025
"""Free space (m) kept between the footprints of any two objects at the start of an episode."""
MAX_TRIES = 3000


def _uniform_band(rng: np.random.Generator, bands: tuple[tuple[float, float], ...]) -> float:
    lo, hi = bands[rng.integers(len(bands))]
    return float(rng.uniform(lo, hi))


def _band(table: dict, shifted: bool, level: int) -> tuple[tuple[float, float], ...]:
    return table[level] if shifted else table["train"]


def _train_allowed(task: str, category: str | None, relation: str | None) -> bool:
    """Whether a (task, target category, relation) combination may appear in a train split."""
    if (task, category) in pools.TASK_HELD_OUT[1]["skill_object"]:
        return False
    if (task, relation) in pools.TASK_HELD_OUT[2]["skill_relation"]:
        return False
    return relation not in pools.TASK_HELD_OUT[3]["relation"]


def _combination(rng, task, obj_split: str, task_shift: bool, level: int) -> tuple[str, str | None]:
    """Draw (target category, relation) for `task` under the split's Task-axis rule."""
    spec = TASKS[task]
    categories = [c for c in pools.OBJECTS[obj_split] if spec.accepts(pools.OBJECT_CATEGORIES[c])]
    if task_shift and level == 1:
        if obj_split == "test":  # every (skill, unseen object) pair is held out
            return categories[rng.integers(len(categories))], spec.relations[rng.integers(len(spec.relations))]
        pairs = [c for t, c in pools.TASK_HELD_OUT[1]["skill_object"] if t == task]
        relations = [r for r in spec.relations if _train_allowed(task, None, r)]
        return pairs[rng.integers(len(pairs))], relations[rng.integers(len(relations))]
    if task_shift and level == 2:
        relations = [r for t, r in pools.TASK_HELD_OUT[2]["skill_relation"] if t == task]
    elif task_shift and level == 3:
        relations = [r for r in spec.relations if r in pools.TASK_HELD_OUT[3]["relation"]]
    else:
        relations = list(spec.relations)
    for _ in range(MAX_TRIES):
        category = categories[rng.integers(len(categories))]
        relation = relations[rng.integers(len(relations))]
        if task_shift:  # levels 2 and 3: a held-out relation with a seen skill-object pair
            ok = _train_allowed(task, category, None)
        else:  # the Task axis stays at its train combinations (unseen objects are new anyway)
            ok = _train_allowed(task, category if obj_split == "train" else None, relation)
        if ok:
            return category, relation
    raise RuntimeError(f"no allowed combination for task {task!r}")


def _object(rng, role, category, pool_split, scale_bands, colors, materials, xy=(0.0, 0.0), yaw=0.0) -> ObjectSpec:
    table = (
        pools.DISTRACTORS
        if role == "distractor"
        else (pools.RECEPTACLES if category in pools.RECEPTACLES else pools.OBJECT_CATEGORIES)
    )
    cat = table[category]
    color = colors[rng.integers(len(colors))]
    rgb = pools.DISTRACTOR_RGB[color] if role == "distractor" else pools.COLORS[color]
    return ObjectSpec(
        role=role,
        category=category,
        shape=cat.shape,
        size=tuple(cat.size),
        scale=_uniform_band(rng, scale_bands),
        color=color,
        rgb=tuple(rgb),
        material=materials[rng.integers(len(materials))],
        xy=tuple(xy),
        yaw=float(yaw),
    )


def _radius(obj: ObjectSpec) -> float:
    return footprint(obj.shape, obj.size, obj.scale)


def _in_box(xy, box, margin=0.0) -> bool:
    return box[0][0] + margin <= xy[0] <= box[0][1] - margin and box[1][0] + margin <= xy[1] <= box[1][1] - margin


def _free(xy, radius, placed) -> bool:
    return all(np.hypot(xy[0] - p[0], xy[1] - p[1]) >= radius + r + CLEARANCE for p, r in placed)


def _layout(rng, task: str, relation: str | None, target: ObjectSpec, reference: ObjectSpec | None, region):
    """Positions of target and reference (and the goal points distractors must keep clear of), or None to retry."""
    rt = _radius(target)
    txy = (rng.uniform(*region[0]), rng.uniform(*region[1]))
    if reference is None:
        return txy, None, [(txy, rt)]
    rr = _radius(reference)
    if task == "push":  # the target starts beyond its goal, on the far side from the reference, and is pushed back
        u = np.asarray(RELATION_DIRECTIONS[relation])
        gap = rt + rr + 0.03
        rxy = np.asarray(txy) - u * (gap + rng.uniform(0.08, 0.13))
        goal = rxy + u * gap
        hand_start = np.asarray(txy) + u * (rt + 0.06)
        keep = [(txy, rt), (tuple(goal), rt), (tuple((goal + txy) / 2), rt), (tuple(hand_start), 0.03)]
        # the reference is only a landmark: it may stand anywhere on the visible table
        if not (_in_box(goal, WORKSPACE) and _in_box(hand_start, REACH) and _in_box(rxy, LANDMARKS)):
            return None
        return txy, tuple(float(v) for v in rxy), keep + [(tuple(rxy), rr)]
    else:
        angle, dist = rng.uniform(-np.pi, np.pi), rng.uniform(rt + rr + 0.06, rt + rr + 0.18)
        rxy = np.asarray(txy) + dist * np.array([np.cos(angle), np.sin(angle)])
        keep = [(txy, rt)]
        if task == "place-beside":
            if relation_holds_xy(relation, txy, rxy, rt, rr):  # already done at the start: draw again
                return None
            goal = rxy + np.asarray(RELATION_DIRECTIONS[relation]) * (rt + rr + 0.03)
            if np.hypot(*(goal - txy)) < 0.08 or not _in_box(goal, WORKSPACE):
                return None
            keep.append((tuple(goal), rt))
    if not _in_box(rxy, WORKSPACE) or not _free(rxy, rr, [(txy, rt)]):
        return None
    return txy, tuple(float(v) for v in rxy), keep + [(tuple(rxy), rr)]


def sample_episode(
    rng: np.random.Generator, suite: str, split: str, level: int, task: str | None, seed: int
) -> EpisodeSpec:
    """Draw one episode of `suite`/`split` (at shift severity `level`) with `rng`; `task` None draws one."""
    entry = get_suite(suite)
    shifted = set(entry.axes) if split == "test" else set()
    scene_shift, obj_shift, task_shift = ("scene" in shifted), ("object" in shifted), ("task" in shifted)
    obj_split = "test" if obj_shift else "train"
    tasks = entry.tasks(split, level)
    if task is None:
        task = tasks[rng.integers(len(tasks))]
    spec_task = TASKS[task]
    category, relation = _combination(rng, task, obj_split, task_shift, level)
    colors = pools.COLOR_POOLS[obj_split]
    materials = pools.MATERIAL_POOLS[obj_split]
    scale = _band(pools.SCALE_RANGES, obj_shift, level)
    region = pools.PLACEMENT_REGIONS[level if obj_shift else "train"]

    for attempt in range(MAX_TRIES):
        if attempt and attempt % 50 == 0:  # this combination may not fit the region: draw another
            category, relation = _combination(rng, task, obj_split, task_shift, level)
        target = _object(rng, "target", category, obj_split, scale, colors, materials, yaw=rng.uniform(-np.pi, np.pi))
        reference = None
        if spec_task.reference == "receptacle":
            names = pools.RECEPTACLE_POOLS[relation][obj_split]
            reference = _object(
                rng,
                "reference",
                names[rng.integers(len(names))],
                obj_split,
                ((0.95, 1.05),),
                colors,
                materials,
                yaw=rng.uniform(-0.3, 0.3),
            )
        elif spec_task.reference == "base":
            names = pools.STACK_BASES[obj_split]
            reference = _object(
                rng,
                "reference",
                names[rng.integers(len(names))],
                obj_split,
                ((1.3, 1.4),),
                colors,
                materials,
                yaw=rng.uniform(-np.pi, np.pi),
            )
        elif spec_task.reference == "object":
            names = [c for c in pools.OBJECTS[obj_split] if c != category]
            reference = _object(
                rng,
                "reference",
                names[rng.integers(len(names))],
                obj_split,
                scale,
                colors,
                materials,
                yaw=rng.uniform(-np.pi, np.pi),
            )
        if reference is not None and reference.color == target.color:
            continue
        layout = _layout(rng, task, relation, target, reference, region)
        if layout is not None:
            break
    else:
        raise RuntimeError(f"could not lay out a {task!r} episode in {MAX_TRIES} tries")
    txy, rxy, placed = layout
    objects = [ObjectSpec(**{**target.__dict__, "xy": tuple(float(v) for v in txy)})]
    if reference is not None:
        objects.append(ObjectSpec(**{**reference.__dict__, "xy": rxy}))

    lo, hi = pools.DISTRACTOR_COUNT[level if scene_shift else "train"]
    names = pools.DISTRACTOR_POOLS["test" if scene_shift else "train"]
    for _ in range(int(rng.integers(lo, hi + 1))):
        d = _object(
            rng,
            "distractor",
            names[rng.integers(len(names))],
            "train",
            ((0.9, 1.1),),
            pools.DISTRACTOR_COLORS,
            ("matte", "plastic"),
            yaw=rng.uniform(-np.pi, np.pi),
        )
        r = _radius(d)
        for _ in range(MAX_TRIES):
            xy = (float(rng.uniform(*WORKSPACE[0])), float(rng.uniform(*WORKSPACE[1])))
            if _free(xy, r, placed):
                objects.append(ObjectSpec(**{**d.__dict__, "xy": xy}))
                placed.append((xy, r))
                break

    tex = {s: pools.TEXTURES[s]["test" if scene_shift else "train"] for s in pools.TEXTURES}
    scene = SceneSpec(
        table_texture=tex["table"][rng.integers(len(tex["table"]))],
        floor_texture=tex["floor"][rng.integers(len(tex["floor"]))],
        wall_texture=tex["wall"][rng.integers(len(tex["wall"]))],
        light_azimuth=_uniform_band(rng, _band(pools.LIGHT["azimuth"], scene_shift, level)),
        light_elevation=_uniform_band(rng, _band(pools.LIGHT["elevation"], scene_shift, level)),
        light_intensity=_uniform_band(rng, _band(pools.LIGHT["intensity"], scene_shift, level)),
        light_tint=_uniform_band(rng, _band(pools.LIGHT["tint"], scene_shift, level)),
        camera_azimuth=_uniform_band(rng, _band(pools.CAMERA["azimuth"], scene_shift, level)),
        camera_elevation=_uniform_band(rng, _band(pools.CAMERA["elevation"], scene_shift, level)),
        camera_distance=_uniform_band(rng, _band(pools.CAMERA["distance"], scene_shift, level)),
    )
    name = lambda o: f"{o.color} {o.category}"  # noqa: E731
    template = int(rng.integers(len(spec_task.templates)))
    instruction = spec_task.instruction(
        template, name(objects[0]), name(objects[1]) if reference is not None else None, relation
    )
    return EpisodeSpec(
        suite=suite,
        split=split,
        level=level if split == "test" else 0,
        task=task,
        relation=relation,
        instruction=instruction,
        objects=tuple(objects),
        scene=scene,
        seed=int(seed),
        max_steps=spec_task.max_steps,
    )
