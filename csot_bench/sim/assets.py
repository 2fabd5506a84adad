"""Locating and caching the robosuite assets the scenes are built from.

robosuite is used as an asset library only (robot and gripper MJCF, meshes, textures); its package is located
without importing it, since its import prints warnings and costs about a second.
"""

from __future__ import annotations

import functools
import importlib.util
import io
import os

import numpy as np

TEXTURE_SIZE = 128
"""Side in pixels that every surface texture is resampled to (the cameras render at 128 px by default)."""


@functools.cache
def robosuite_assets() -> str:
    """Return the `models/assets` folder of the installed robosuite package."""
    spec = importlib.util.find_spec("robosuite")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("robosuite is not installed; csot_bench takes its Panda model and textures from it")
    path = os.path.join(spec.submodule_search_locations[0], "models", "assets")
    if not os.path.isdir(path):
        raise FileNotFoundError(f"robosuite assets folder not found at {path}")
    return path


def asset_path(*parts: str) -> str:
    """Absolute path of a file inside robosuite's assets folder."""
    return os.path.join(robosuite_assets(), *parts)


@functools.cache
def texture_rgb(name: str) -> bytes:
    """Decode robosuite texture `name` (file stem) once per process, resampled to TEXTURE_SIZE², as RGB bytes."""
    from PIL import Image

    with open(asset_path("textures", f"{name}.png"), "rb") as f:
        img = Image.open(io.BytesIO(f.read())).convert("RGB")
    img = img.resize((TEXTURE_SIZE, TEXTURE_SIZE), Image.BILINEAR)
    return np.asarray(img, dtype=np.uint8).tobytes()


@functools.cache
def file_bytes(path: str) -> bytes:
    """Read a (mesh) file once per process."""
    with open(path, "rb") as f:
        return f.read()
