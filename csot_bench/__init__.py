"""CSOT-Bench: generalization of manipulation policies across unseen Scenes, Objects and Tasks.

`import csot_bench` registers `CSOT/Scene-v0`, `CSOT/Object-v0`, `CSOT/Task-v0` and `CSOT/Compound-v0`.
This package never imports torch.
"""

from importlib.metadata import PackageNotFoundError, version

from csot_bench.envs import registration as _registration  # noqa: F401  (registers the env ids)

try:
    __version__ = version("csot-bench")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0"
