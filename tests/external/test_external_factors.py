"""Scene factors of the external suites: train and test pools disjoint, test bands graded by level, factors
really applied to the native models."""

import gymnasium as gym
import numpy as np
import pytest

import csot_bench  # noqa: F401
from csot_bench.external.scene_factors import sample_factors
from csot_bench.factors import pools
from csot_bench.sim import geometry

SEEDS = range(40)


def _in_bands(value, bands):
    return any(lo <= value <= hi for lo, hi in bands)


@pytest.mark.parametrize("level", [1, 2, 3])
def test_sampled_pools_disjoint_and_graded(level):
    train = [sample_factors(np.random.default_rng(s), "train", level) for s in SEEDS]
    test = [sample_factors(np.random.default_rng(s), "test", level) for s in SEEDS]
    for surface in ("table", "floor", "wall"):
        seen_train = {getattr(f, f"{surface}_texture") for f, _ in train}
        seen_test = {getattr(f, f"{surface}_texture") for f, _ in test}
        assert seen_train <= set(pools.TEXTURES[surface]["train"]) and seen_test <= set(pools.TEXTURES[surface]["test"])
        assert not seen_train & seen_test
    for f, chosen in test:
        for name, table in (("light", pools.LIGHT), ("camera", pools.CAMERA)):
            for key, bands in table.items():
                value = getattr(f, f"{name}_{key}")
                assert _in_bands(value, bands[level]) and not _in_bands(value, bands["train"]), (name, key, value)
        lo, hi = pools.DISTRACTOR_COUNT[level]
        assert lo <= len(chosen) <= hi
        assert {c for c, _ in chosen} <= set(pools.DISTRACTOR_POOLS["test"])
    for f, chosen in train:
        assert _in_bands(f.camera_azimuth, pools.CAMERA["azimuth"]["train"])
        assert {c for c, _ in chosen} <= set(pools.DISTRACTOR_POOLS["train"])


@pytest.mark.parametrize("env_id, task", [("CSOT/MetaWorld-Scene-v0", "pick-place-v3"), ("CSOT/Fetch-Scene-v0", "push")])
def test_factors_applied_in_place(env_id, task):
    env = gym.make(env_id, split="test", level=3, task=task).unwrapped
    for seed in (0, 1):
        _, info = env.reset(seed=seed)
        f, h, m, d = env.episode.scene, env.native.handles, env.native.model, env.native.data
        assert all(m.geom_matid[g] == h.materials[("table", f.table_texture)] for g in h.surface_geoms["table"])
        assert all(m.geom_matid[g] == h.materials[("floor", f.floor_texture)] for g in h.surface_geoms["floor"])
        lookat = np.asarray(h.layout.lookat)
        eye = lookat + geometry.spherical_offset(f.camera_azimuth + h.layout.azimuth_offset, f.camera_elevation, f.camera_distance)
        assert np.allclose(d.cam_xpos[h.agentview], eye)
        assert np.isclose(np.linalg.norm(d.cam_xpos[h.agentview] - lookat), f.camera_distance)
        assert np.allclose(m.light_diffuse[h.key_light][1], f.light_intensity)
        assert pools.DISTRACTOR_COUNT[3][0] <= len(f.distractors) <= pools.DISTRACTOR_COUNT[3][1]
        for k, dist in enumerate(f.distractors):  # on the table where the spec says, from the test pool
            pos = d.xpos[h.slot_bodies[k]]
            assert np.allclose(pos[:2], dist.xy, atol=1e-6) and abs(pos[2] - h.layout.table_z) < 0.06
            assert dist.category in pools.DISTRACTOR_POOLS["test"]
        for k in range(len(f.distractors), h.n_slots):  # unused slots are parked, hidden and without contacts
            assert d.xpos[h.slot_bodies[k]][2] < -4
        assert info["factors"]["scene.distractors"] == len(f.distractors)
    env.close()
