"""A tiny HDF5 demo file in the robomimic/CSOT-Bench layout, for the agent tests (no simulator).

Each frame shows a red target square (label 3) and a blue plate (label 4) at demo-specific positions and a grey
gripper blob (label 2) that moves towards the target; the action is the (scaled) direction from the gripper to
the target, so the actions are a function of the images and the proprioception.
"""

from __future__ import annotations

import json

import h5py
import numpy as np

from csot_bench.labels import HAND, REFERENCE, TARGET

CAMS = ("agentview", "wrist")


def _K(size: int) -> np.ndarray:
    f = size * 1.2
    return np.array([[f, 0, size / 2 - 0.5], [0, f, size / 2 - 0.5], [0, 0, 1]], np.float32)


def _T(z: float) -> np.ndarray:
    T = np.eye(4, dtype=np.float32)
    T[:3, :3] = np.diag([1, -1, -1])  # camera looking down at the table
    T[2, 3] = z
    return T


def make_frames(rng: np.random.Generator, T: int, size: int) -> dict[str, np.ndarray]:
    target = rng.uniform(0.2, 0.8, size=2)
    plate = rng.uniform(0.2, 0.8, size=2)
    hand = rng.uniform(0.2, 0.8, size=2)
    obs: dict[str, list] = {
        k: []
        for k in ["proprio"] + [f"{c}_{s}" for c in CAMS for s in ("rgb", "depth", "mask", "intrinsics", "extrinsics")]
    }
    actions = []
    for _t in range(T):
        step = np.clip(target - hand, -0.05, 0.05)
        actions.append(np.r_[step / 0.05, 0.0, 0.0, 0.0, 0.0, 1.0 if np.linalg.norm(target - hand) < 0.05 else -1.0])
        for ci, cam in enumerate(CAMS):
            rgb = np.full((size, size, 3), 40 + 30 * ci, np.uint8)
            mask = np.zeros((size, size), np.uint8)
            for centre, lab, col in (
                (plate, REFERENCE, (30, 30, 220)),
                (target, TARGET, (220, 30, 30)),
                (hand, HAND, (160, 160, 160)),
            ):
                c = (centre * size).astype(int)
                r = size // 10
                sl = (slice(max(c[1] - r, 0), c[1] + r), slice(max(c[0] - r, 0), c[0] + r))
                rgb[sl] = col
                mask[sl] = lab
            obs[f"{cam}_rgb"].append(rgb)
            obs[f"{cam}_mask"].append(mask)
            obs[f"{cam}_depth"].append(np.full((size, size), 1.0 + 0.2 * ci, np.float32))
            obs[f"{cam}_intrinsics"].append(_K(size))
            obs[f"{cam}_extrinsics"].append(_T(1.0 + 0.2 * ci))
        quat = np.array([0, 1, 0, 0], np.float32)
        obs["proprio"].append(np.r_[hand, 0.1, quat, 0.04, np.zeros(7)].astype(np.float32))
        hand = hand + step
    out = {k: np.stack(v) for k, v in obs.items()}
    out["actions"] = np.stack(actions).astype(np.float32)
    return out


def write_demo_file(path: str, n_demos: int = 2, T: int = 12, size: int = 128, seed: int = 0) -> str:
    """Write `n_demos` demos of `T` frames to `path` (with a `stats` group) and return the path."""
    rng = np.random.default_rng(seed)
    all_actions, all_proprio = [], []
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        for i in range(n_demos):
            frames = make_frames(rng, T, size)
            g = data.create_group(f"demo_{i}")
            obs = g.create_group("obs")
            for k, v in frames.items():
                if k != "actions":
                    obs.create_dataset(k, data=v)
            g.create_dataset("actions", data=frames["actions"])
            g.create_dataset("states", data=np.zeros((T, 4)))
            g.create_dataset("rewards", data=np.zeros(T, np.float32))
            g.create_dataset("dones", data=np.zeros(T, bool))
            g.attrs["instruction"] = ["put the red block on the plate", "pick up the red block"][i % 2]
            g.attrs["task"] = ["place", "pick"][i % 2]
            g.attrs["episode_spec"] = json.dumps({"seed": i})
            g.attrs["num_samples"] = T
            all_actions.append(frames["actions"])
            all_proprio.append(frames["proprio"])
        st = f.create_group("stats")
        for key, arr in (("actions", np.concatenate(all_actions)), ("proprio", np.concatenate(all_proprio))):
            s = st.create_group(key)
            s["mean"], s["std"] = arr.mean(0), arr.std(0)
            s["q01"], s["q99"] = np.quantile(arr, 0.01, 0), np.quantile(arr, 0.99, 0)
            s["min"], s["max"] = arr.min(0), arr.max(0)
    return path


def observation(size: int = 128, seed: int = 0, with_masks: bool = False) -> dict:
    """One env-style observation (no batch dim)."""
    frames = make_frames(np.random.default_rng(seed), 1, size)
    obs = {k: v[0] for k, v in frames.items() if k != "actions" and (with_masks or not k.endswith("_mask"))}
    obs["instruction"] = "put the red block on the plate"
    return obs
