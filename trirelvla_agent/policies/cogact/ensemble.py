"""CogACT's adaptive action ensembling: the actions that overlapping chunks predicted for the current step are
averaged with weights exp(alpha * cos(a_i, a_newest)) (normalised), so that earlier predictions that agree with
the newest one count more and diverging ones (another mode of the action distribution) count less."""

from __future__ import annotations

from collections import deque

import numpy as np


def ensemble_weights(candidates: np.ndarray, newest: np.ndarray, alpha: float) -> np.ndarray:
    """Normalised weights (N,) of the candidate actions (N, A) for one step, given the newest prediction (A,)."""
    c = np.asarray(candidates, dtype=np.float64)
    n = np.asarray(newest, dtype=np.float64)
    if c.ndim != 2 or n.shape != c.shape[1:]:
        raise ValueError(f"candidates {c.shape} and newest {n.shape}: expected (N, A) and (A,)")
    cos = c @ n / np.maximum(np.linalg.norm(c, axis=1) * np.linalg.norm(n), 1e-8)
    w = np.exp(alpha * cos)
    return w / w.sum()


class AdaptiveEnsembler:
    """Chunks predicted at steps `start` (each (T, A)); `action(step)` combines those that cover `step`."""

    def __init__(self, alpha: float) -> None:
        self.alpha = alpha
        self.chunks: deque[tuple[int, np.ndarray]] = deque()

    def reset(self) -> None:
        """Forget every chunk (start of an episode)."""
        self.chunks.clear()

    def add(self, start: int, chunk: np.ndarray) -> None:
        """Record the chunk (T, A) predicted at step `start` (the newest)."""
        self.chunks.append((start, np.asarray(chunk)))

    def action(self, step: int) -> np.ndarray:
        """The ensembled action (A,) of `step`; chunks that end before it are dropped."""
        while self.chunks and self.chunks[0][0] + len(self.chunks[0][1]) <= step:
            self.chunks.popleft()
        cands = [chunk[step - start] for start, chunk in self.chunks if 0 <= step - start < len(chunk)]
        if not cands:
            raise ValueError(f"no predicted chunk covers step {step}")
        c = np.stack(cands)  # oldest first, newest last
        w = ensemble_weights(c, c[-1], self.alpha)
        return (w[:, None] * c).sum(0).astype(np.float32)
