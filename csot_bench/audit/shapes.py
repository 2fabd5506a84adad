"""Shape distance between object categories: whether a held-out object is a new shape or a near copy.

A category's shape is summarised by its family (how it is built: `extruded` for flat-topped prisms, boxes,
cylinders and the robosuite box and can meshes; `round` for spheres, ellipsoids and capsules; `tapered` for
pyramids; `irregular` for the bread mesh; `flat` and `walled` for receptacles) and by the half extents of its
bounding box at scale 1 (the two horizontal ones sorted, so the distance ignores yaw):

    shape_distance(a, b) = [family(a) != family(b)] + max_i |ln(extent_a,i / extent_b,i)|

Two shapes of one family are near copies unless one extent differs by a factor of exp(SHAPE_DISTANCE_MIN)
(42%); shapes of two families are always apart.
"""

from __future__ import annotations

import math

import numpy as np

from csot_bench.factors import pools

SHAPE_DISTANCE_MIN = 0.35
"""Least shape distance of a held-out category from every train category (and of a level-1 Task pair's object
from every train object its skill is trained with)."""

_FAMILY = {
    "box": "extruded",
    "cylinder": "extruded",
    "bar3": "extruded",
    "sphere": "round",
    "ellipsoid": "round",
    "capsule": "round",
    "mesh:can": "extruded",
    "mesh:milk": "extruded",
    "mesh:cereal": "extruded",
    "mesh:bottle": "extruded",
    "mesh:bread": "irregular",
    "mesh:lemon": "round",
    "plate": "flat",
    "hexplate": "flat",
    "tray": "flat",
    "board": "flat",
    "bin": "walled",
    "basket": "walled",
}


def family(shape: str) -> str:
    """Shape family (see the module docstring)."""
    if shape.startswith("prism"):
        return "extruded"
    if shape.startswith("pyramid"):
        return "tapered"
    return _FAMILY[shape]


def half_extents(shape: str, size: tuple[float, ...]) -> tuple[float, float, float]:
    """Half extents (x, y, z) of the shape's bounding box at scale 1, the horizontal two sorted largest first."""
    s = [float(v) for v in size]
    if shape in ("box", "tray", "bin", "board", "ellipsoid"):
        ext = s[:3]
    elif shape in ("cylinder", "plate", "hexplate", "basket"):
        ext = [s[0], s[0], s[1]]
    elif shape == "sphere":
        ext = [s[0]] * 3
    elif shape == "capsule":  # lying on its side
        ext = [s[0] + s[1], s[0], s[0]]
    elif shape == "bar3":
        ext = [s[1], s[0] * math.sqrt(3) / 2, 0.75 * s[0]]
    elif shape.startswith(("prism", "pyramid")):
        n = int(shape.lstrip("prismyad"))
        angles = np.arange(n) * 2 * np.pi / n + np.pi / n
        ext = [s[0] * float(np.ptp(np.cos(angles))) / 2, s[0] * float(np.ptp(np.sin(angles))) / 2, s[1]]
    elif shape.startswith("mesh:"):
        from csot_bench.sim.shapes import _stl_half_extents

        ext = [v * s[0] for v in _stl_half_extents(shape[len("mesh:") :])]
    else:
        raise ValueError(f"unknown shape {shape!r}")
    a, b = sorted(ext[:2], reverse=True)
    return (a, b, ext[2])


def category(name: str) -> pools.Category:
    """The category called `name` in any of the pools' tables."""
    for table in (pools.OBJECT_CATEGORIES, pools.RECEPTACLES, pools.DISTRACTORS):
        if name in table:
            return table[name]
    raise KeyError(name)


def shape_distance(a: str, b: str) -> float:
    """Shape distance (module docstring) between categories `a` and `b` (names in any pools table)."""
    ca, cb = category(a), category(b)
    ea, eb = half_extents(ca.shape, ca.size), half_extents(cb.shape, cb.size)
    term = max(abs(math.log(x / y)) for x, y in zip(ea, eb))
    return float(family(ca.shape) != family(cb.shape)) + term


def train_shapes() -> tuple[str, ...]:
    """Every category a train episode shows: train objects, stack bases, receptacles and distractors."""
    names = [*pools.OBJECTS["train"], *pools.STACK_BASES["train"], *pools.DISTRACTOR_POOLS["train"]]
    names += [n for split in pools.RECEPTACLE_POOLS.values() for n in split["train"]]
    return tuple(dict.fromkeys(names))


def held_out_shapes() -> dict[str, tuple[str, ...]]:
    """Held-out categories per kind."""
    return {
        "object": pools.OBJECTS["test"],
        "stack base": pools.STACK_BASES["test"],
        "receptacle": tuple(n for split in pools.RECEPTACLE_POOLS.values() for n in split["test"]),
        "distractor": pools.DISTRACTOR_POOLS["test"],
    }


def nearest_train(name: str) -> tuple[str, float]:
    """The train category nearest in shape to `name` (itself excluded) and the distance; receptacles are compared
    with receptacles, the other kinds with every train category that is not a receptacle."""
    receptacle = name in pools.RECEPTACLES
    names = [n for n in train_shapes() if n != name and (n in pools.RECEPTACLES) == receptacle]
    return min(((n, shape_distance(name, n)) for n in names), key=lambda t: t[1])


def task_pair_twins() -> list[tuple[str, str, str, float]]:
    """(skill, held-out object, nearest train object trained with that skill, distance) of each level-1 pair."""
    from csot_bench.episodes.sampler import _train_allowed
    from csot_bench.tasks import TASKS

    out = []
    for task, obj in pools.TASK_HELD_OUT[1]["skill_object"]:
        spec = TASKS[task]
        trained = [
            c
            for c in pools.OBJECTS["train"]
            if c != obj and spec.accepts(pools.OBJECT_CATEGORIES[c]) and _train_allowed(task, c, None)
        ]
        near = min(trained, key=lambda c: shape_distance(obj, c))
        out.append((task, obj, near, shape_distance(obj, near)))
    return out
