"""In drawn episodes no train value appears in a test episode and no test value in a train one, for every object."""

import numpy as np
import pytest

from csot_bench.episodes.sampler import in_placement, sample_episode
from csot_bench.factors import pools
from csot_bench.suites import get_suite, suite_names

N = 300
CASES = [(s, "train", 1) for s in suite_names(external=False)] + [
    (s, "test", lv) for s in suite_names(external=False) for lv in pools.LEVELS
]


def _within(value, bands):
    return any(lo <= value <= hi for lo, hi in bands)


def _draw(suite, split, level):
    rng = np.random.default_rng([7, pools.LEVELS.index(level), len(suite)])
    return [sample_episode(rng, suite, split, level, None, i) for i in range(N)]


def _receptacle_split(name):
    for split in pools.RECEPTACLE_POOLS.values():
        for key in ("train", "test"):
            if name in split[key]:
                return key
    return None


@pytest.mark.parametrize("suite,split,level", CASES)
def test_drawn_episodes_keep_every_object_on_its_side_of_every_factor(suite, split, level):
    axes = set(get_suite(suite).axes) if split == "test" else set()
    scene_key = "test" if "scene" in axes else "train"
    obj_key = "test" if "object" in axes else "train"
    counts = set()
    for e in _draw(suite, split, level):
        s = e.scene
        assert s.table_texture in pools.TEXTURES["table"][scene_key]
        assert s.wall_texture in pools.TEXTURES["wall"][scene_key]
        assert s.floor_texture == pools.FLOOR_TEXTURE
        bands = (lambda t: t[level]) if scene_key == "test" else (lambda t: t["train"])
        for name, table in (("light", pools.LIGHT), ("camera", pools.CAMERA)):
            for factor, t in table.items():
                assert _within(getattr(s, f"{name}_{factor}"), bands(t)), (name, factor)
        distractors = [o for o in e.objects if o.role == "distractor"]
        counts.add(len(distractors))
        assert all(o.category in pools.DISTRACTOR_POOLS[scene_key] for o in distractors)
        region = level if obj_key == "test" else None
        for o in e.objects:  # every object, not only the target
            assert in_placement(o.xy, region), (o.role, o.category, o.xy)
        for o in e.objects:
            if o.role == "distractor":
                continue
            if o.category in pools.RECEPTACLES:
                assert _receptacle_split(o.category) == obj_key, o.category
            elif o.role == "reference" and e.task == "stack":
                assert o.category in pools.STACK_BASES[obj_key]
            else:
                assert o.category in pools.OBJECTS[obj_key], (o.role, o.category)
                assert _within(o.scale, pools.SCALE_RANGES[level if obj_key == "test" else "train"])
            assert o.color in pools.COLOR_POOLS[obj_key] and o.material in pools.MATERIAL_POOLS[obj_key]
        if "task" in axes:
            held = pools.TASK_HELD_OUT
            if level == 1:
                assert (e.task, e.objects[0].category) in held[1]["skill_object"] or obj_key == "test"
                assert (e.task, e.relation) not in held[2]["skill_relation"]  # no level-2 value at level 1
                assert e.relation not in held[3]["relation"]
            elif level == 2:
                assert (e.task, e.relation) in held[2]["skill_relation"]
            else:
                assert e.relation in held[3]["relation"]
        else:
            assert (e.task, e.objects[0].category) not in pools.TASK_HELD_OUT[1]["skill_object"]
            assert (e.task, e.relation) not in pools.TASK_HELD_OUT[2]["skill_relation"]
            assert e.relation not in pools.TASK_HELD_OUT[3]["relation"]
    lo, hi = pools.DISTRACTOR_COUNT[level if scene_key == "test" else "train"]
    assert counts <= set(range(lo, hi + 1))
