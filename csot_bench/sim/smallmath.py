"""Small-vector math in a fixed order of operations, for everything whose result feeds actions or physics.

NumPy's `@`, `np.dot`, `np.linalg.norm` of a 1-D array and `np.linalg.inv` call BLAS / LAPACK, whose results
can differ in the last bits with the thread count and the CPU kernel the library picks at run time. A step that
must be a function of (episode, state, action) alone uses these instead: Python float sums in index order and
elementwise NumPy operations (exact IEEE double arithmetic, the same in every process and thread setting).
"""

from __future__ import annotations

import math

import numpy as np


def dot(a, b) -> float:
    """Sum of a[i] * b[i] over i in increasing order, in double precision."""
    s = 0.0
    for x, y in zip(np.asarray(a, dtype=np.float64).tolist(), np.asarray(b, dtype=np.float64).tolist(), strict=True):
        s += x * y
    return s


def norm(v) -> float:
    """Euclidean length of a 1-D vector: sqrt(dot(v, v))."""
    return math.sqrt(dot(v, v))


def rows_dot(rows: np.ndarray, v) -> np.ndarray:
    """(N,) `rows @ v` for (N, D) rows: column by column, rows[:, 0] * v[0] + rows[:, 1] * v[1] + ..."""
    rows = np.asarray(rows, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    out = rows[:, 0] * v[0]
    for j in range(1, rows.shape[1]):
        out = out + rows[:, j] * v[j]
    return out


def rows_norm(rows: np.ndarray) -> np.ndarray:
    """(N,) Euclidean length of each row of (N, D) `rows`."""
    rows = np.asarray(rows, dtype=np.float64)
    return np.sqrt(rows_dot(rows * rows, np.ones(rows.shape[1])))


def matvec(mat: np.ndarray, v) -> np.ndarray:
    """`mat @ v` for a small (M, D) matrix and a (D,) vector."""
    return rows_dot(mat, v)


def rotate_rows(points: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """(N, 3) `points @ mat.T`: each row of `points` rotated by the (3, 3) `mat`."""
    points = np.asarray(points, dtype=np.float64)
    mat = np.asarray(mat, dtype=np.float64)
    return np.stack([rows_dot(points, mat[i]) for i in range(mat.shape[0])], axis=1)
