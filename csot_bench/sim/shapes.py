"""Geometry of object categories, distractors and receptacles, added to an MjSpec body.

Primitive shapes become MuJoCo primitives; `prism<N>` and `pyramid<N>` shapes are convex N-gon prism and pyramid
meshes made here, `bar3` a triangular prism lying on a side face; `mesh:<stem>` uses robosuite's object meshes
(collision STL). Receptacles are composed of boxes and cylinders (plate, tray, bin, basket, board).
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from csot_bench.sim.assets import asset_path, file_bytes
from csot_bench.sim.robot import ROBOT_CONTYPE, WORLD_CONTYPE

G = mujoco.mjtGeom
OBJECT_FRICTION = (1.0, 0.01, 0.002)
"""Sliding, torsional and rolling friction of objects."""
ROLLING_SHAPES = ("sphere", "ellipsoid", "capsule", "mesh:lemon")
"""Shapes that get rolling friction (condim 6), so a released ball stops; the rest use condim 4 (30% cheaper)."""
RECEPTACLE_MASS = 0.6


def _prism_vertices(sides: int, radius: float, half_height: float) -> list[float]:
    angles = np.arange(sides) * 2 * np.pi / sides + np.pi / sides
    ring = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
    verts = [(x, y, z) for z in (-half_height, half_height) for x, y in ring]
    return [float(c) for v in verts for c in v]


def _bar_vertices(radius: float, half_length: float) -> list[float]:
    """An equilateral triangle in the (y, z) plane, flat side down, extruded along x."""
    angles = np.pi / 2 + np.arange(3) * 2 * np.pi / 3
    verts = [(x, radius * np.cos(a), radius * np.sin(a)) for x in (-half_length, half_length) for a in angles]
    return [float(c) for v in verts for c in v]


def _pyramid_vertices(sides: int, radius: float, half_height: float) -> list[float]:
    angles = np.arange(sides) * 2 * np.pi / sides + np.pi / sides
    verts = [(radius * np.cos(a), radius * np.sin(a), -half_height) for a in angles] + [(0.0, 0.0, half_height)]
    return [float(c) for v in verts for c in v]


def _geom(body: mujoco.MjsBody, material: str, **kw) -> mujoco.MjsGeom:
    geom = body.add_geom(**kw)
    geom.material = material
    geom.contype, geom.conaffinity = WORLD_CONTYPE, WORLD_CONTYPE | ROBOT_CONTYPE
    geom.condim = 4
    geom.friction = OBJECT_FRICTION
    geom.solref = [0.01, 1.0]
    return geom


def add_shape(spec: mujoco.MjSpec, body: mujoco.MjsBody, shape: str, size: tuple[float, ...], scale: float,
              material: str, density: float = 400.0) -> list[mujoco.MjsGeom]:
    """Add the geoms of `shape` at `scale` to `body` (body frame at the shape's centre, z up); return them."""
    s = [float(v) * scale for v in size]
    if shape == "box":
        geoms = [_geom(body, material, type=G.mjGEOM_BOX, size=s)]
    elif shape == "cylinder":
        geoms = [_geom(body, material, type=G.mjGEOM_CYLINDER, size=[s[0], s[1], 0])]
    elif shape == "capsule":  # lying on its side: standing on a hemisphere it would topple
        geoms = [_geom(body, material, type=G.mjGEOM_CAPSULE, size=[s[0], s[1], 0], quat=[0.7071068, 0.7071068, 0, 0])]
    elif shape == "sphere":
        geoms = [_geom(body, material, type=G.mjGEOM_SPHERE, size=[s[0], 0, 0])]
    elif shape == "ellipsoid":
        geoms = [_geom(body, material, type=G.mjGEOM_ELLIPSOID, size=s)]
    elif shape.startswith(("prism", "pyramid")) or shape == "bar3":
        name = f"{body.name}_{shape}"
        if shape == "bar3":
            verts = _bar_vertices(s[0], s[1])
        elif shape.startswith("prism"):
            verts = _prism_vertices(int(shape[len("prism"):]), s[0], s[1])
        else:
            verts = _pyramid_vertices(int(shape[len("pyramid"):]), s[0], s[1])
        spec.add_mesh(name=name, uservert=verts)
        geoms = [_geom(body, material, type=G.mjGEOM_MESH, meshname=name)]
    elif shape.startswith("mesh:"):
        stem = shape[len("mesh:"):]
        name = f"{body.name}_{stem}"
        spec.add_mesh(name=name, file=asset_path("objects", "meshes", f"{stem}.stl"), scale=[s[0]] * 3)
        geoms = [_geom(body, material, type=G.mjGEOM_MESH, meshname=name)]
    else:
        geoms = _add_receptacle(spec, body, shape, s, material)
        for geom in geoms:
            geom.mass = RECEPTACLE_MASS / len(geoms)
        return geoms
    for geom in geoms:
        geom.density = density
        geom.condim = 6 if shape in ROLLING_SHAPES else 4
    return geoms


def _walls(body, material, half_x, half_y, height, thickness=0.006):
    """Four upright walls of a rectangle (outer half extents) standing on z = 0."""
    z = height / 2
    return [
        _geom(body, material, type=G.mjGEOM_BOX, size=[half_x, thickness, z], pos=[0, sign * (half_y - thickness), z])
        for sign in (-1, 1)
    ] + [
        _geom(body, material, type=G.mjGEOM_BOX, size=[thickness, half_y - 2 * thickness, z], pos=[sign * (half_x - thickness), 0, z])
        for sign in (-1, 1)
    ]


def _add_receptacle(spec, body, shape, s, material):
    """Receptacles: body frame at the centre of the base's underside (z = 0 on the table)."""
    if shape == "plate":
        return [_geom(body, material, type=G.mjGEOM_CYLINDER, size=[s[0], s[1], 0], pos=[0, 0, s[1]])]
    if shape == "hexplate":
        name = f"{body.name}_hexplate"
        spec.add_mesh(name=name, uservert=_prism_vertices(6, s[0], s[1]))
        return [_geom(body, material, type=G.mjGEOM_MESH, meshname=name, pos=[0, 0, s[1]])]
    if shape == "board":
        return [_geom(body, material, type=G.mjGEOM_BOX, size=[s[0], s[1], s[2]], pos=[0, 0, s[2]])]
    if shape == "tray":
        base = _geom(body, material, type=G.mjGEOM_BOX, size=[s[0], s[1], 0.005], pos=[0, 0, 0.005])
        return [base] + _walls(body, material, s[0], s[1], 0.005 + s[2])
    if shape == "bin":
        base = _geom(body, material, type=G.mjGEOM_BOX, size=[s[0], s[1], 0.004], pos=[0, 0, 0.004])
        return [base] + _walls(body, material, s[0], s[1], 2 * s[2])
    if shape == "basket":
        radius, height, sides, thickness = s[0], 2 * s[1], 8, 0.006
        base = _geom(body, material, type=G.mjGEOM_CYLINDER, size=[radius, 0.004, 0], pos=[0, 0, 0.004])
        half_side = radius * np.tan(np.pi / sides)
        walls = []
        for k in range(sides):
            a = 2 * np.pi * k / sides
            walls.append(_geom(body, material, type=G.mjGEOM_BOX, size=[thickness, half_side, height / 2],
                               pos=[(radius - thickness) * np.cos(a), (radius - thickness) * np.sin(a), height / 2],
                               quat=[np.cos(a / 2), 0, 0, np.sin(a / 2)]))
        return [base] + walls
    raise ValueError(f"unknown shape {shape!r}")


@functools.cache
def _stl_half_extents(stem: str) -> tuple[float, float, float]:
    """Half extents (x, y, z) of a robosuite object mesh at scale 1, read from its binary STL."""
    raw = np.frombuffer(file_bytes(asset_path("objects", "meshes", f"{stem}.stl")), dtype=np.uint8, offset=84)
    faces = raw[: len(raw) // 50 * 50].reshape(-1, 50)
    verts = faces[:, 12:48].copy().view(np.float32).reshape(-1, 3)
    return tuple(float(v) for v in (verts.max(0) - verts.min(0)) / 2)


def footprint(shape: str, size: tuple[float, ...], scale: float) -> float:
    """Radius (m) of the shape's footprint on the table about its centre, at any yaw (used to space objects)."""
    s = [float(v) * scale for v in size]
    if shape in ("box", "tray", "bin", "board"):
        return float(np.hypot(s[0], s[1]))
    if shape == "ellipsoid":
        return max(s[0], s[1])
    if shape == "capsule":
        return s[0] + s[1]
    if shape == "bar3":
        return float(np.hypot(s[1], s[0] * np.sqrt(3) / 2))
    if shape.startswith("mesh:"):
        hx, hy, _ = _stl_half_extents(shape[len("mesh:"):])
        return float(np.hypot(hx, hy) * s[0])
    return s[0]  # cylinder, capsule, sphere, prisms, plates, basket: first parameter is the radius
