"""Every factor of variation of CSOT-Bench and its disjoint train and test pools, kept as data in one place.

The three axes follow paper section 4.1: Scene (textures, lighting, camera pose, distractors), Object (category,
size, colour and material, placement region) and Task (skill x object x goal-relation combinations). Each factor
has a train pool (the fine-tuning distribution) and a test pool with no value in common; continuous factors
have a test band per severity `level` (1 mild .. 3 severe) that lies outside the train range. Changing any value
here changes the benchmark: bump the `-vN` of the env ids and EPISODE_LIST_VERSION.
"""

from __future__ import annotations

from dataclasses import dataclass

LEVELS = (1, 2, 3)
SPLITS = ("train", "test")


@dataclass(frozen=True)
class Category:
    """An object category: its shape and the words the instructions use for it."""

    name: str
    """Noun used in instructions ("block", "bottle", ...)."""
    shape: str
    """`box`, `cylinder`, `sphere`, `capsule`, `ellipsoid`, `prism<N>` (an N-sided prism mesh made here), `bar3`
    (a triangular prism lying on a side face, its axis along x), `pyramid<N>` (an N-sided pyramid mesh) or
    `mesh:<stem>` (a robosuite object mesh)."""
    size: tuple[float, ...]
    """Shape parameters in metres at scale 1: box half-sizes (x, y, z); cylinder/capsule (radius, half-height);
    sphere (radius,); ellipsoid half-axes; prism, pyramid (circumradius, half-height); bar3
    (circumradius, half-length); mesh: the uniform mesh scale."""
    upright: bool = True
    """Whether the object has an upright pose that a placement must keep (false for balls)."""
    stackable: bool = False
    """Whether its top and bottom are flat enough to stack it."""
    pushable: bool = True
    """Whether it slides without tipping when pushed low (false for tall, narrow objects)."""


# fmt: off
OBJECT_CATEGORIES: dict[str, Category] = {c.name: c for c in (
    # train pool (8)
    Category("block", "box", (0.022, 0.022, 0.022), stackable=True),
    Category("canister", "cylinder", (0.022, 0.03), stackable=True),
    Category("ball", "sphere", (0.025,), upright=False),
    Category("bottle", "mesh:bottle", (0.6,), pushable=False),
    Category("can", "mesh:can", (0.8,), stackable=True),
    Category("milk carton", "mesh:milk", (0.65,), pushable=False),
    Category("hexagonal prism", "prism6", (0.025, 0.022), stackable=True),
    Category("bread", "mesh:bread", (0.8,)),
    # test pool (4): held-out categories, each a new shape (SHAPE_DISTANCE_MIN from every train object)
    Category("disc", "cylinder", (0.026, 0.009), stackable=True),
    Category("cereal box", "mesh:cereal", (0.55,), pushable=False),
    Category("triangular prism", "prism3", (0.034, 0.012), stackable=True),
    Category("capsule", "capsule", (0.018, 0.025), upright=False),
)}
# fmt: on
OBJECTS = {
    "train": ("block", "canister", "ball", "bottle", "can", "milk carton", "hexagonal prism", "bread"),
    "test": ("disc", "cereal box", "triangular prism", "capsule"),
}

RECEPTACLES: dict[str, Category] = {c.name: c for c in (
    Category("plate", "plate", (0.075, 0.008)),
    Category("tray", "tray", (0.08, 0.065, 0.01)),
    Category("bin", "bin", (0.075, 0.075, 0.035)),
    Category("board", "board", (0.11, 0.045, 0.008)),
    Category("basket", "basket", (0.065, 0.05)),
)}
"""Reference objects of `place-on` (flat: plate, tray, board) and `place-in` (walled: bin, basket)."""
RECEPTACLE_POOLS = {
    "on": {"train": ("plate", "tray"), "test": ("board",)},
    "inside": {"train": ("bin",), "test": ("basket",)},
}

STACK_BASES = {"train": ("block", "canister"), "test": ("disc",)}
"""Categories a `stack` target is put on (scaled up x1.3 so the top object fits)."""

COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.12, 0.1), "green": (0.15, 0.65, 0.2), "blue": (0.12, 0.3, 0.85),
    "yellow": (0.95, 0.85, 0.1), "orange": (0.95, 0.5, 0.08), "purple": (0.55, 0.2, 0.7),
    "pink": (0.98, 0.55, 0.7), "cyan": (0.1, 0.8, 0.85), "brown": (0.45, 0.28, 0.12), "black": (0.08, 0.08, 0.09),
}
COLOR_POOLS = {"train": ("red", "green", "blue", "yellow", "orange", "purple"), "test": ("pink", "cyan", "brown", "black")}

MATERIALS: dict[str, tuple[float, float, float]] = {
    "matte": (0.0, 0.0, 1.0), "plastic": (0.3, 0.15, 1.0), "glossy": (1.0, 0.02, 1.0), "metallic": (1.0, 0.02, 0.5),
}
"""Material name -> (specular, shininess, albedo) of the object's surface: a low shininess spreads the key light's
highlight over the object (a high one shrinks it below a pixel at 128 px); the albedo scales the colour's diffuse
reflectance (metals reflect little diffusely)."""
MATERIAL_POOLS = {"train": ("matte", "plastic"), "test": ("glossy", "metallic")}

SCALE_RANGES = {"train": ((0.9, 1.1),), 1: ((0.8, 0.88), (1.12, 1.2)), 2: ((0.75, 0.8), (1.2, 1.25)), 3: ((0.7, 0.75), (1.25, 1.3))}
"""Uniform size scale of target and reference objects: train range, then test bands per level (disjoint)."""

PLACEMENT_TRAIN = ((-0.2, 0.05), (-0.13, 0.13))
"""Train placement rectangle ((x_lo, x_hi), (y_lo, y_hi)) in the table frame (the robot base is at x = -0.56,
facing +x): in every train episode, and in every test episode of a suite that does not shift the Object axis,
the centre of every object (target, reference, distractors) lies in it."""
PLACEMENT_RINGS = {1: (0.02, 0.07), 2: (0.07, 0.13), 3: (0.13, 0.2)}
"""Object-axis test placement per level: every object's centre lies at a distance (the larger of its x and y
distances) in [lo, hi] outside the train rectangle, on the reachable table (the front strip and both sides)."""

# Scene axis.
TEXTURES = {
    "table": {"train": ("light-wood", "dark-wood", "gray-woodgrain", "wood-varnished-panels"), "test": ("blue-wood", "red-wood", "steel-brushed", "clay")},
    "floor": {"train": ("light-gray-floor-tile", "wood-tiles", "gray-felt"), "test": ("dirt", "steel-scratched", "clay")},
    "wall": {"train": ("white-plaster", "light-gray-plaster", "cream-plaster", "white-bricks"), "test": ("gray-plaster", "brass-ambra", "steel-scratched", "glass")},
}
"""robosuite texture stems per surface. Every held-out table and wall texture is at least IMAGE_DISTANCE_MIN from
every train one in rendered crops, and its pattern correlates at most PATTERN_CORRELATION_MAX with every train
texture of any surface (see `csot_bench.audit.factors`)."""
FLOOR_TEXTURE = "light-gray-floor-tile"
"""The core suites' floor: it is out of the third-person camera's view at every pose, so it is not a factor there
(the external suites, whose floors are in view, draw `TEXTURES["floor"]`)."""

LIGHT = {
    # (azimuth deg, elevation deg) of the key light direction, intensity, colour temperature shift
    "azimuth": {"train": ((-30.0, 30.0),), 1: ((40.0, 65.0), (-65.0, -40.0)), 2: ((65.0, 100.0), (-100.0, -65.0)), 3: ((100.0, 150.0), (-150.0, -100.0))},
    "elevation": {"train": ((55.0, 80.0),), 1: ((41.0, 49.0),), 2: ((34.0, 41.0),), 3: ((25.0, 34.0),)},
    "intensity": {"train": ((0.6, 0.9),), 1: ((0.45, 0.55), (0.95, 1.05)), 2: ((0.35, 0.45), (1.05, 1.15)), 3: ((0.25, 0.35), (1.15, 1.3))},
    "tint": {"train": ((-0.05, 0.05),), 1: ((-0.19, -0.13), (0.13, 0.19)), 2: ((-0.27, -0.19), (0.19, 0.27)), 3: ((-0.36, -0.27), (0.27, 0.36))},
}
"""Key-light factors: direction (azimuth, elevation), intensity and tint (+ warm, - cool)."""

CAMERA = {
    "azimuth": {"train": ((-8.0, 8.0),), 1: ((10.0, 16.0), (-16.0, -10.0)), 2: ((16.0, 26.0), (-26.0, -16.0)), 3: ((26.0, 38.0), (-38.0, -26.0))},
    "elevation": {"train": ((28.0, 36.0),), 1: ((38.0, 42.0), (22.0, 26.0)), 2: ((42.0, 48.0), (18.0, 22.0)), 3: ((48.0, 56.0), (14.0, 18.0))},
    "distance": {"train": ((0.85, 0.95),), 1: ((0.79, 0.83), (0.97, 1.01)), 2: ((0.74, 0.79), (1.01, 1.08)), 3: ((0.69, 0.74), (1.08, 1.16))},
}
"""Third-person camera pose about the look-at point: azimuth from the table's +x axis, elevation, distance (m)."""

MARGINS = {
    "scale": 0.02,
    "light azimuth": 10.0, "light elevation": 6.0, "light intensity": 0.05, "light tint": 0.08,
    "camera azimuth": 2.0, "camera elevation": 2.0, "camera distance": 0.02,
    "placement": PLACEMENT_RINGS[1][0],
}
"""Least gap between a continuous factor's train range and any of its test bands (degrees, metres, or units of
the factor); `csot_bench.audit.factors` checks every band against it."""

DISTRACTORS: dict[str, Category] = {c.name: c for c in (
    Category("die", "box", (0.015, 0.015, 0.015)),
    Category("marble", "sphere", (0.016,), upright=False),
    Category("peg", "cylinder", (0.01, 0.03)),
    Category("domino", "box", (0.025, 0.012, 0.006)),
    Category("pyramid", "pyramid4", (0.024, 0.02)),
    Category("wedge", "bar3", (0.012, 0.03)),
    Category("egg", "ellipsoid", (0.028, 0.016, 0.015), upright=False),  # on its side; on its tip it topples
    Category("pentagon", "prism5", (0.02, 0.01)),
)}
DISTRACTOR_POOLS = {"train": ("die", "marble", "peg", "domino"), "test": ("pyramid", "wedge", "egg", "pentagon")}
DISTRACTOR_COUNT = {"train": (0, 2), 1: (3, 3), 2: (4, 4), 3: (5, 5)}
"""Inclusive (min, max) number of distractors: train, then per test level (disjoint from the train counts)."""
DISTRACTOR_COLORS = ("white", "gray", "beige", "teal")
DISTRACTOR_RGB = {"white": (0.9, 0.9, 0.9), "gray": (0.5, 0.5, 0.52), "beige": (0.85, 0.78, 0.6), "teal": (0.1, 0.5, 0.5)}

# Task axis: skills, goal relations and which combinations are seen in training.
SPATIAL_RELATIONS = ("left of", "right of", "in front of", "behind")
"""Relations in the robot's frame: left = +y, front = +x (away from the robot base)."""
TASK_HELD_OUT = {
    1: {"skill_object": (("lift", "ball"), ("place-in", "bread"), ("push", "bread"), ("reach", "ball"))},
    2: {"skill_relation": (("push", "right of"), ("place-beside", "in front of"))},
    3: {"relation": ("behind",)},
}
"""Task-axis test combinations, never sampled by any train split: level 1 holds out skill x object pairs, level 2
skill x relation pairs, level 3 a goal relation ("behind") that no training task uses. A level-1 object is at
least SHAPE_DISTANCE_MIN from every train object its skill is trained with (no trained twin): the ball and the
bread are the train objects with no near shape in the train pool (every stackable target has one, so `stack`
has no level-1 pair)."""
