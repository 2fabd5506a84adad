"""Held-out objects are new shapes, not renamed near copies of a train object."""

import pytest

from csot_bench.audit import shapes
from csot_bench.factors import pools

HELD_OUT = [(kind, name) for kind, names in shapes.held_out_shapes().items() for name in names]


@pytest.mark.parametrize("kind,name", HELD_OUT)
def test_every_held_out_category_is_far_in_shape_from_every_train_category(kind, name):
    near, d = shapes.nearest_train(name)
    assert d >= shapes.SHAPE_DISTANCE_MIN, f"{kind} {name} is a near copy of {near} (shape distance {d:.2f})"
    assert name not in shapes.train_shapes()


def test_level_1_task_pairs_have_no_trained_twin():
    for task, obj, near, d in shapes.task_pair_twins():
        assert d >= shapes.SHAPE_DISTANCE_MIN, f"({task}, {obj}) has the trained twin ({task}, {near}): {d:.2f}"


def test_the_held_out_stack_base_is_no_train_category():
    for base in pools.STACK_BASES["test"]:
        assert base not in pools.OBJECTS["train"] and pools.OBJECT_CATEGORIES[base].stackable


def test_shape_distance_finds_the_known_near_copies():
    assert shapes.shape_distance("can", "canister") < shapes.SHAPE_DISTANCE_MIN
    assert shapes.shape_distance("block", "hexagonal prism") < shapes.SHAPE_DISTANCE_MIN
    assert shapes.shape_distance("bottle", "milk carton") < shapes.SHAPE_DISTANCE_MIN
    assert shapes.shape_distance("ball", "bread") >= 1.0  # two families
