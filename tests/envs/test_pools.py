"""Train and test pools are disjoint, in the data and in what the samplers actually draw."""

import numpy as np
import pytest

from csot_bench.episodes.sampler import in_placement, sample_episode
from csot_bench.factors import pools
from csot_bench.suites import suite_names


def test_discrete_pools_are_disjoint():
    for surface, split in pools.TEXTURES.items():
        assert not set(split["train"]) & set(split["test"]), surface
    for name, table in [
        ("objects", pools.OBJECTS),
        ("colors", pools.COLOR_POOLS),
        ("materials", pools.MATERIAL_POOLS),
        ("distractors", pools.DISTRACTOR_POOLS),
        ("stack bases", pools.STACK_BASES),
    ]:
        assert not set(table["train"]) & set(table["test"]), name
    for relation, split in pools.RECEPTACLE_POOLS.items():
        assert not set(split["train"]) & set(split["test"]), relation
    assert len(pools.OBJECTS["train"]) >= 8 and len(pools.OBJECTS["test"]) >= 4


def _overlaps(a, b):
    return a[0] < b[1] and b[0] < a[1]


@pytest.mark.parametrize("table", [pools.SCALE_RANGES, *pools.LIGHT.values(), *pools.CAMERA.values()])
def test_continuous_test_bands_lie_outside_the_train_range(table):
    for level in pools.LEVELS:
        for band in table[level]:
            for train in table["train"]:
                assert not _overlaps(band, train), (band, train)


def _draw(suite, split, level, n=250, seed=0):
    rng = np.random.default_rng(seed)
    return [sample_episode(rng, suite, split, level, None, i) for i in range(n)]


def _within(value, bands):
    return any(lo <= value <= hi for lo, hi in bands)


@pytest.mark.parametrize("level", pools.LEVELS)
def test_scene_test_split_draws_only_held_out_scene_values(level):
    train = _draw("scene", "train", level)
    test = _draw("scene", "test", level)
    for surface in ("table", "wall"):  # the floor is out of view: fixed, not a factor
        seen = {getattr(e.scene, f"{surface}_texture") for e in train}
        held = {getattr(e.scene, f"{surface}_texture") for e in test}
        assert seen <= set(pools.TEXTURES[surface]["train"]) and held <= set(pools.TEXTURES[surface]["test"])
    for e in test:
        assert _within(e.scene.camera_azimuth, pools.CAMERA["azimuth"][level])
        assert _within(e.scene.light_intensity, pools.LIGHT["intensity"][level])
        assert all(o.category in pools.DISTRACTOR_POOLS["test"] for o in e.objects if o.role == "distractor")
        assert e.objects[0].category in pools.OBJECTS["train"]  # the other axes stay at train values
    for e in train:
        assert _within(e.scene.camera_azimuth, pools.CAMERA["azimuth"]["train"])
        assert all(o.category in pools.DISTRACTOR_POOLS["train"] for o in e.objects if o.role == "distractor")


@pytest.mark.parametrize("level", pools.LEVELS)
def test_object_test_split_draws_only_held_out_object_values(level):
    test = _draw("object", "test", level)
    for e in test:
        target = e.objects[0]
        assert target.category in pools.OBJECTS["test"] and target.color in pools.COLOR_POOLS["test"]
        assert target.material in pools.MATERIAL_POOLS["test"] and _within(target.scale, pools.SCALE_RANGES[level])
        assert all(in_placement(o.xy, level) for o in e.objects)
    for e in _draw("object", "train", level):
        target = e.objects[0]
        assert target.category in pools.OBJECTS["train"] and _within(target.scale, pools.SCALE_RANGES["train"])
        assert all(in_placement(o.xy, None) for o in e.objects)


def test_no_train_split_ever_draws_a_held_out_task_combination():
    held_pairs = set(pools.TASK_HELD_OUT[1]["skill_object"])
    held_relations = set(pools.TASK_HELD_OUT[2]["skill_relation"])
    for suite in suite_names(external=False):
        for e in _draw(suite, "train", 1, n=400, seed=1):
            assert (e.task, e.objects[0].category) not in held_pairs
            assert (e.task, e.relation) not in held_relations
            assert e.relation not in pools.TASK_HELD_OUT[3]["relation"]


@pytest.mark.parametrize("level", pools.LEVELS)
def test_task_test_split_draws_only_held_out_combinations(level):
    for e in _draw("task", "test", level, n=150):
        if level == 1:
            assert (e.task, e.objects[0].category) in set(pools.TASK_HELD_OUT[1]["skill_object"])
        elif level == 2:
            assert (e.task, e.relation) in set(pools.TASK_HELD_OUT[2]["skill_relation"])
        else:
            assert e.relation in pools.TASK_HELD_OUT[3]["relation"]
