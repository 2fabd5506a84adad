"""CSOT-Bench: generalization of manipulation policies across unseen Scenes, Objects and Tasks.

`import csot_bench` fills the suite table (`csot_bench.suites`) and registers the env ids `CSOT/Scene-v0`,
`CSOT/Object-v0`, `CSOT/Task-v0`, `CSOT/Compound-v0`, `CSOT/MetaWorld-Scene-v0` and `CSOT/Fetch-Scene-v0`.
This package never imports torch.
"""

from importlib.metadata import PackageNotFoundError, version

from csot_bench.envs import registration as _core_suites  # noqa: F401  (the core suites and their env ids)
from csot_bench.external import registration as _external_suites  # noqa: F401  (loads no simulator package)

try:
    __version__ = version("csot-bench")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0"
