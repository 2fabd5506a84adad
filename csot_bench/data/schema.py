"""On-disk layout of a CSOT-Bench demonstration file (robomimic / LIBERO HDF5 layout).

```
/                                   attrs: env_id, env_kwargs (JSON), package_version, mask_labels (JSON),
                                           created (ISO 8601 UTC), generation_args (JSON), format_version,
                                           generation_run (JSON), code_fingerprint
/data                               attrs: total (frames), num_demos, env_args (robomimic-style JSON)
/data/demo_N                        attrs: instruction, task, episode_spec (JSON), seed, attempt, num_samples
/data/demo_N/obs/<camera>_rgb       (T, H, W, 3) uint8
/data/demo_N/obs/<camera>_mask      (T, H, W) uint8, values in csot_bench.labels.MASK_LABELS
/data/demo_N/obs/<camera>_depth     (T, H, W) float32 metres              (only with --depth)
/data/demo_N/obs/<camera>_intrinsics (T, 3, 3) float32                    (only with --depth)
/data/demo_N/obs/<camera>_extrinsics (T, 4, 4) float32                    (only with --depth)
/data/demo_N/obs/proprio            (T, 15) float32 (csot_bench.labels.PROPRIO_LAYOUT)
/data/demo_N/actions                (T, 7) float32
/data/demo_N/states                 (T, S) float64, env.get_state() before action t (CSOTEnv.state_layout)
/data/demo_N/rewards                (T,) float32
/data/demo_N/dones                  (T,) bool
/stats/<actions|proprio>/<mean|std|q01|q99|min|max>   (D,) float32
```
Demo keys are `demo_0 .. demo_{M-1}`, grouped by task in the order of the generation's task list and, within
a task, in attempt order.
"""

from __future__ import annotations

from typing import Any

FORMAT_VERSION = 1
"""Bumped whenever the layout below changes incompatibly."""

DATA_GROUP = "data"
OBS_GROUP = "obs"
STATS_GROUP = "stats"
DEMO_PREFIX = "demo_"

ACTIONS = "actions"
STATES = "states"
REWARDS = "rewards"
DONES = "dones"
PROPRIO = "proprio"
PER_STEP_KEYS = (ACTIONS, STATES, REWARDS, DONES)
"""Datasets directly under `data/demo_N`, all with a leading (T,) axis."""

STATS_KEYS = (ACTIONS, PROPRIO)
"""Arrays whose normalization statistics are stored under `stats/`."""
STAT_NAMES = ("mean", "std", "q01", "q99", "min", "max")

# File attributes.
ATTR_ENV_ID = "env_id"
ATTR_ENV_KWARGS = "env_kwargs"
ATTR_PACKAGE_VERSION = "package_version"
ATTR_MASK_LABELS = "mask_labels"
ATTR_CREATED = "created"
ATTR_GENERATION_ARGS = "generation_args"
ATTR_FORMAT_VERSION = "format_version"

# Demo attributes.
ATTR_INSTRUCTION = "instruction"
ATTR_TASK = "task"
ATTR_EPISODE_SPEC = "episode_spec"
ATTR_SEED = "seed"
ATTR_ATTEMPT = "attempt"
ATTR_NUM_SAMPLES = "num_samples"
DEMO_ATTRS = (ATTR_INSTRUCTION, ATTR_TASK, ATTR_EPISODE_SPEC, ATTR_NUM_SAMPLES)
"""Demo attributes every reader relies on."""

# Compression. Measured on this 2-core CPU (h5py 3.16 / HDF5 2.0) on 100 rendered 128x128 MuJoCo frames
# of a textured table scene, chunk = 1 frame:
#   RGB   lzf   1.31x, write 110 MB/s, read 3500 frames/s | gzip-1 1.64x, 70 MB/s, 2500 frames/s
#         gzip-4 1.63x, 49 MB/s (no gain over gzip-1)      | chunk = 8 frames: read of one frame 5x slower
#   mask  lzf   30x, 485 MB/s                              | gzip-1 48x, 496 MB/s | gzip-4 67x, 295 MB/s
# gzip-1 makes RGB files 20% smaller than lzf, and 70 MB/s is ~1400 frames/s, far above the simulator's
# rendering rate, so writing is never the bottleneck; gzip is also readable by every HDF5 build (lzf is
# h5py-only). One-frame chunks keep random access for observation windows cheap.
# fletcher32 checksums make a corrupt chunk an error on read instead of silently wrong pixels.
_IMAGE = {"compression": "gzip", "compression_opts": 1, "fletcher32": True}
_MASK = {"compression": "gzip", "compression_opts": 4, "fletcher32": True}
_FLOAT_IMAGE = {"compression": "gzip", "compression_opts": 1, "shuffle": True, "fletcher32": True}
_VECTOR = {"compression": "gzip", "compression_opts": 4, "shuffle": True, "fletcher32": True}


def dataset_options(key: str, shape: tuple[int, ...]) -> dict[str, Any]:
    """Chunking and filter keyword arguments of `h5py.Group.create_dataset` for one array.

    Args:
        key: Dataset name (an obs key such as `agentview_rgb`, or `actions`, `states`, ...).
        shape: Full shape of the array, leading axis time.

    Returns:
        Keyword arguments: `chunks` plus compression filters.
    """
    if len(shape) >= 3 and (key.endswith("_rgb") or key.endswith("_mask") or key.endswith("_depth")):
        opts = _IMAGE if key.endswith("_rgb") else _MASK if key.endswith("_mask") else _FLOAT_IMAGE
        return {"chunks": (1, *shape[1:]), **opts}
    # Small per-step arrays: chunks of up to 256 steps.
    rows = max(1, min(256, shape[0] if shape else 1))
    return {"chunks": (rows, *shape[1:]) if shape else None, **_VECTOR}


def demo_key(index: int) -> str:
    """Name of the `index`-th demo group (`demo_0`, `demo_1`, ...)."""
    return f"{DEMO_PREFIX}{index}"


def demo_sort_key(key: str) -> int:
    """Numeric order of demo keys (`demo_10` after `demo_9`)."""
    if not key.startswith(DEMO_PREFIX) or not key[len(DEMO_PREFIX) :].isdigit():
        raise ValueError(f"not a demo key: {key!r}")
    return int(key[len(DEMO_PREFIX) :])
