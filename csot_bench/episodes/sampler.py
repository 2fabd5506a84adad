"""Drawing episode specs from a suite's split: a pure function of the env's `np_random`.

A suite shifts its own axis at test time and keeps the others at their train pools; `compound` shifts all three.
Train splits of every suite are the same fine-tuning distribution, which excludes every held-out combination.
Placement applies to every object (target, reference, distractors): all of them stand in the train rectangle, or
all in the test ring of the level when the Object axis is shifted.
"""

from __future__ import annotations

import numpy as np

from csot_bench.experts.push_routes import (
    GOAL_GAP,
    PASS_UNDER,
    REACH,
    push_goal,
    push_routes,
    rest_top,
    route_clear,
)
from csot_bench.factors import pools
from csot_bench.sim.shapes import footprint
from csot_bench.spec import LANDMARKS, WORKSPACE, EpisodeSpec, ObjectSpec, SceneSpec
from csot_bench.suites import get_suite
from csot_bench.tasks import TASKS
from csot_bench.tasks.base import RELATION_DIRECTIONS, RELATION_GAP

CLEARANCE = 0.025
"""Free space (m) kept between the footprints of any two objects at the start of an episode."""
MAX_TRIES = 3000


def _uniform_band(rng: np.random.Generator, bands: tuple[tuple[float, float], ...]) -> float:
    lo, hi = bands[rng.integers(len(bands))]
    return float(rng.uniform(lo, hi))


def _band(table: dict, shifted: bool, level: int) -> tuple[tuple[float, float], ...]:
    return table[level] if shifted else table["train"]


def placement_distance(xy) -> float:
    """How far (m) point `xy` lies outside the train placement rectangle: the larger of its x and y distances
    (0 inside)."""
    (xlo, xhi), (ylo, yhi) = pools.PLACEMENT_TRAIN
    return max(xlo - xy[0], xy[0] - xhi, ylo - xy[1], xy[1] - yhi, 0.0)


def in_placement(xy, level: int | None) -> bool:
    """Whether `xy` lies in the train placement rectangle (`level` None) or in the test ring of `level`."""
    if level is None:
        return _in_box(xy, pools.PLACEMENT_TRAIN)
    lo, hi = pools.PLACEMENT_RINGS[level]
    return lo <= placement_distance(xy) <= hi


def _placement_xy(rng, level: int | None, box=WORKSPACE):
    """A uniform point of `box` in the placement region of `level` (None: train), or None after many tries."""
    if level is None:
        (xlo, xhi), (ylo, yhi) = pools.PLACEMENT_TRAIN
        box = ((max(xlo, box[0][0]), min(xhi, box[0][1])), (max(ylo, box[1][0]), min(yhi, box[1][1])))
    for _ in range(200):
        xy = (float(rng.uniform(*box[0])), float(rng.uniform(*box[1])))
        if in_placement(xy, level):
            return xy
    return None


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
            relations = [r for r in spec.relations if _train_allowed(task, None, r)]  # no level-2/3 relation
            return categories[rng.integers(len(categories))], relations[rng.integers(len(relations))]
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


START_GAP = (RELATION_GAP + 0.015, RELATION_GAP + 0.12)
"""Free gap (m) between the footprint circles of target and reference at the start of a relation task: beyond
RELATION_GAP, so that no relation holds at reset whatever the bearing."""
RELATION_TASKS = ("place-beside",)
"""Relation tasks whose start layout `_layout` draws without the relation; push is drawn the same way, with its
routes besides (`_push_layout`)."""


def _relation_goals(rxy, rt: float, rr: float) -> dict[str, np.ndarray]:
    """The goal point of each relation beside a reference at `rxy`."""
    return {r: np.asarray(rxy) + np.asarray(u) * (rt + rr + GOAL_GAP) for r, u in RELATION_DIRECTIONS.items()}


def _relation_spot(rng, relation: str, offset, rt: float, rr: float, region):
    """Target and reference centres, the target at `offset` from the reference, both in the region and with the
    goal of `relation` on the workspace, or None when many placements in the region find none."""
    for _ in range(100):
        txy = _placement_xy(rng, region)
        if txy is None:
            continue
        rxy = np.asarray(txy) - offset
        if (
            _in_box(rxy, WORKSPACE)
            and in_placement(rxy, region)
            and _in_box(_relation_goals(rxy, rt, rr)[relation], WORKSPACE)
        ):
            return txy, tuple(float(v) for v in rxy)
    return None


def _push_spot(rng, relation: str, offset, rt: float, rr: float, tall: bool, region):
    """Target and reference centres, the target at `offset` from the reference, both in the region, the reference
    on LANDMARKS, the relation's goal on the workspace and a push route to it within REACH (`push_routes`), or None
    when many placements in the region find none."""
    for _ in range(100):
        txy = _placement_xy(rng, region)
        if txy is None:
            continue
        rxy = (txy[0] - float(offset[0]), txy[1] - float(offset[1]))
        if not (_in_box(rxy, LANDMARKS) and in_placement(rxy, region)):
            continue
        if _in_box(push_goal(rxy, rt, rr, relation), WORKSPACE) and push_routes(
            txy, rxy, rt, rr, relation, REACH, tall
        ):
            return txy, rxy
    return None


class _PushRoutes:
    """Each relation's push routes from the start layout (`push_routes`: within REACH where the relation has one
    there, else anywhere) that the distractors placed so far leave clear."""

    def __init__(self, rt: float, routes: dict[str, list]):
        self.rt, self.routes = rt, routes

    @classmethod
    def plan(cls, txy, rxy, rt: float, rr: float, tall: bool) -> _PushRoutes:
        args = (txy, rxy, rt, rr)
        routes = {
            r: push_routes(*args, r, REACH, tall) or push_routes(*args, r, None, tall) for r in RELATION_DIRECTIONS
        }
        return cls(rt, routes)

    def admit(self, distractor: ObjectSpec) -> _PushRoutes | None:
        """The routes the `distractor` leaves clear, or None when it blocks every route of some relation. Only the
        target's and the fingers' sweep count here: a tall distractor beside the hand's body (`PushExpert` then
        prefers a route clear of that too) would leave too few layouts."""
        obstacle = [(*distractor.xy, _radius(distractor), False)]
        kept = {r: [p for p in routes if route_clear(p, self.rt, obstacle)] for r, routes in self.routes.items()}
        return _PushRoutes(self.rt, kept) if all(kept.values()) else None


def _push_layout(rng, relation: str, target: ObjectSpec, reference: ObjectSpec, region):
    """Positions of target and reference in a push, the circles distractors keep clear of, and the routes they must
    leave (`_PushRoutes`), or None to retry.

    The relative layout is drawn without the relation, as in place-beside: the target's bearing from the reference
    uniform on the circle, the gap between their footprints in START_GAP (where no relation holds). It is kept only
    if, for every relation, some placement in the region has the relation's goal on the workspace and a push route
    to it within REACH (going around the reference where the target starts on another side); the pair is then
    placed where the instructed relation's route fits. Distractors keep clear of target, reference and every
    relation's goal, and must leave every relation at least one of its routes (either way round the reference)."""
    rt, rr = _radius(target), _radius(reference)
    tall = rest_top(reference) > PASS_UNDER
    angle = rng.uniform(-np.pi, np.pi)
    offset = (rt + rr + rng.uniform(*START_GAP)) * np.array([np.cos(angle), np.sin(angle)])
    spot = _push_spot(rng, relation, offset, rt, rr, tall, region)
    others = (r for r in RELATION_DIRECTIONS if r != relation)
    if spot is None or any(_push_spot(rng, r, offset, rt, rr, tall, region) is None for r in others):
        return None
    txy, rxy = spot
    goals = [(push_goal(rxy, rt, rr, r), rt) for r in RELATION_DIRECTIONS]
    return txy, rxy, [(txy, rt), *goals, (rxy, rr)], _PushRoutes.plan(txy, rxy, rt, rr, tall)


def _layout(rng, task: str, relation: str | None, target: ObjectSpec, reference: ObjectSpec | None, region):
    """Positions of target and reference (and the goal points distractors must keep clear of), or None to retry.
    Both centres lie in the placement region `region` (a test level, or None for the train rectangle).

    In place-beside the relative layout is drawn first and without the relation: the target's bearing from the
    reference uniform on the circle, the gap between their footprints in START_GAP (where no relation holds).
    That bearing and gap are kept only if the pair fits the region with the goal of every relation on the
    workspace, so which bearings occur does not depend on the instructed one; the pair is then placed where the
    instructed relation's goal is on the workspace, and distractors keep clear of every relation's goal. A push is
    laid out the same way, with push routes besides (`_push_layout`)."""
    rt = _radius(target)
    if task == "push" and reference is not None:
        return _push_layout(rng, relation, target, reference, region)
    if task in RELATION_TASKS and reference is not None:
        rr = _radius(reference)
        angle = rng.uniform(-np.pi, np.pi)
        offset = (rt + rr + rng.uniform(*START_GAP)) * np.array([np.cos(angle), np.sin(angle)])
        spot = _relation_spot(rng, relation, offset, rt, rr, region)
        others = (r for r in RELATION_DIRECTIONS if r != relation)
        if spot is None or any(_relation_spot(rng, r, offset, rt, rr, region) is None for r in others):
            return None
        txy, rxy = spot
        goals = [(tuple(g), rt) for g in _relation_goals(rxy, rt, rr).values()]  # all of them: the same keep-out
        return txy, rxy, [(txy, rt), *goals, (rxy, rr)]
    txy = _placement_xy(rng, region)
    if txy is None:
        return None
    if reference is None:
        return txy, None, [(txy, rt)]
    rr = _radius(reference)
    angle, dist = rng.uniform(-np.pi, np.pi), rng.uniform(rt + rr + 0.06, rt + rr + 0.18)
    rxy = np.asarray(txy) + dist * np.array([np.cos(angle), np.sin(angle)])
    if not _in_box(rxy, WORKSPACE) or not _free(rxy, rr, [(txy, rt)]) or not in_placement(rxy, region):
        return None
    return txy, tuple(float(v) for v in rxy), [(txy, rt), (tuple(rxy), rr)]


DISTRACTOR_TRIES = 10
"""Times the distractors of a push are placed anew around one start layout before a new layout is drawn."""


def _place_distractors(rng, distractors: list[ObjectSpec], region, keep, routes=None) -> list[ObjectSpec] | None:
    """The distractors at free points of the placement region `region`, or None when one finds no spot. In a push
    (`routes` given) each must also leave every relation a route, and the placement is tried DISTRACTOR_TRIES
    times."""
    for _ in range(DISTRACTOR_TRIES if routes is not None else 1):
        placed = _place_each(rng, distractors, region, keep, routes)
        if placed is not None:
            return placed
    return None


def _place_each(rng, distractors: list[ObjectSpec], region, keep, routes) -> list[ObjectSpec] | None:
    """One try of `_place_distractors`: each distractor at the first of 60 drawn points that is free (and leaves
    the `routes`, where given)."""
    keep, out = list(keep), []
    for d in distractors:
        r = _radius(d)
        for _ in range(60):
            xy = _placement_xy(rng, region)
            if xy is None or not _free(xy, r, keep):
                continue
            spot = ObjectSpec(**{**d.__dict__, "xy": xy})
            narrowed = routes.admit(spot) if routes is not None else None
            if routes is None or narrowed is not None:
                out.append(spot)
                keep.append((xy, r))
                routes = narrowed
                break
        else:
            return None
    return out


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
    region = level if obj_shift else None  # every object's placement: the test ring of `level` or the train box
    lo, hi = pools.DISTRACTOR_COUNT[level if scene_shift else "train"]
    names = pools.DISTRACTOR_POOLS["test" if scene_shift else "train"]
    distractors = [
        _object(
            rng,
            "distractor",
            names[rng.integers(len(names))],
            "train",
            ((0.9, 1.1),),
            pools.DISTRACTOR_COLORS,
            ("matte", "plastic"),
            yaw=rng.uniform(-np.pi, np.pi),
        )
        for _ in range(int(rng.integers(lo, hi + 1)))
    ]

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
        if layout is None:
            continue
        placed = _place_distractors(rng, distractors, region, *layout[2:])
        if placed is not None:  # every distractor found a free spot in the region: the count stays as drawn
            break
    else:
        raise RuntimeError(f"could not lay out a {task!r} episode in {MAX_TRIES} tries")
    txy, rxy = layout[:2]
    objects = [ObjectSpec(**{**target.__dict__, "xy": tuple(float(v) for v in txy)})]
    if reference is not None:
        objects.append(ObjectSpec(**{**reference.__dict__, "xy": rxy}))
    objects.extend(placed)

    tex = {s: pools.TEXTURES[s]["test" if scene_shift else "train"] for s in ("table", "wall")}
    scene = SceneSpec(
        table_texture=tex["table"][rng.integers(len(tex["table"]))],
        floor_texture=pools.FLOOR_TEXTURE,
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
