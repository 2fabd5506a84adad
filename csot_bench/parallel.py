"""Settings for worker processes: one compute thread each, so K workers use K cores.

A single env process otherwise keeps both cores of a 2-core machine busy: OpenBLAS's threads spin after the
controller's 6x6 solves, and llvmpipe renders with a thread per core. Measured with
`benchmarks/eval_speed.py --episodes 20` (random agent, no rendering): 2 processes 24,495 -> 44,281 episodes/h
(1.02x -> 1.82x over one process) once the children start with these variables.
"""

from __future__ import annotations

import os

SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "LP_NUM_THREADS": "1"}


def single_threaded_children() -> None:
    """Make processes started from now on (spawn / forkserver) use one BLAS, OpenMP and llvmpipe thread each;
    a value the user set is kept. Call before starting a pool: numpy reads these when a child imports it."""
    for key, value in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(key, value)
