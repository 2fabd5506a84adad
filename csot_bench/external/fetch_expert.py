"""A phase-based scripted expert for the Fetch tasks, acting on the native state (proportional moves of the mocap).

- reach: straight to the goal.
- push / slide: go above a point behind the object (seen from the goal), descend, push along the object-goal
  line with a lateral correction, slowing down near the goal; re-align (lift, move behind, descend) whenever the
  object has left the line. Slide pushes the puck the whole way, slowly at the end (the table is slippery).
- pick-and-place: above the block with the fingers open, descend, close, lift, carry to the goal, hold there.
"""

from __future__ import annotations

import numpy as np

from csot_bench.sim.smallmath import dot, norm

SLIDE_COEF = 0.8
"""Sliding distance (m) of the puck per squared strike action (measured: 0.2 m at 0.5, 0.4 m at 0.7)."""
SLIDE_LONG = 0.03
"""Aim this far (m) past the goal: success is checked every step, so a puck passing within 5 cm counts, while
one that stops short out of the arm's reach is lost."""
SLIDE_DEFLECT = 1.15
"""Measured ratio tan(strike angle) / tan(puck course angle), angles from +x."""
SLIDE_GAP = 0.065
"""Distance (m) behind the puck's centre where a strike starts."""
GAIN = 12.0
"""Action per metre of error (one action unit moves the mocap 5 cm)."""


def _move(error: np.ndarray, gain: float = GAIN, limit: float = 1.0) -> np.ndarray:
    return np.clip(np.asarray(error) * gain, -limit, limit)


class FetchExpert:
    """Scripted Fetch expert; `act(env)` reads `env.native_state()` (28 values, see `FetchSceneEnv`)."""

    def __init__(self, task: str, rng: np.random.Generator | None = None):
        if task not in ("reach", "push", "slide", "pick-and-place"):
            raise ValueError(f"no Fetch expert for task {task!r}; valid: ['reach', 'push', 'slide', 'pick-and-place']")
        self.task, self.phase = task, "start"
        self._last_obj = None

    def act(self, env) -> np.ndarray:
        s = env.native_state()
        grip, goal = s[0:3], s[25:28]
        if self.task == "reach":
            self.phase = "reach"
            return np.append(_move(goal - grip), 0.0).astype(np.float32)
        obj = s[3:6]
        if self.task == "pick-and-place":
            return self._pick(grip, obj, goal, s[9:11].sum()).astype(np.float32)
        if self.task == "slide":
            return self._slide(grip, obj, goal).astype(np.float32)
        return self._push(grip, obj, goal).astype(np.float32)

    def _slide(self, grip, obj, goal) -> np.ndarray:
        """Strike the puck towards the goal at the speed whose sliding distance is the remaining distance
        (d = SLIDE_COEF * a^2, measured on the native table), lift clear while it slides, strike again if short."""
        step = obj[:2] - self._last_obj[:2] if self._last_obj is not None else np.zeros(2)
        self._last_obj = obj.copy()
        # still sliding (the puck creeps a long way on this table) and towards the goal: let it go
        moving = norm(step) > 0.001 and dot(step, goal[:2] - obj[:2]) > 0
        if self.phase == "strike":
            along = dot(grip[:2] - self._strike_from, self._u)
            if along < SLIDE_GAP + 0.02:
                return np.array([*(self._u * self._a), (obj[2] - grip[2]) * GAIN, 0.0])
            self.phase, self._waited = "wait", 0
        if self.phase == "wait":
            self._waited += 1
            if moving and self._waited < 80:
                return np.array([0.0, 0.0, (obj[2] + 0.08 - grip[2]) * GAIN, 0.0])
            self.phase = "align"
        to_goal = goal[:2] - obj[:2]
        u = to_goal / max(norm(to_goal), 1e-6)
        # the fingers' flat front face (normal +x) deflects the puck towards +x: tan(out) ~ tan(in) / SLIDE_DEFLECT,
        # so strike along a direction turned away from x by that much
        u = np.array([u[0], u[1] * SLIDE_DEFLECT]) / np.hypot(u[0], u[1] * SLIDE_DEFLECT)
        behind = obj[:2] - u * SLIDE_GAP
        if norm(grip[:2] - behind) > 0.008:
            self.phase = "align"
            height = obj[2] + 0.06
            if grip[2] < height - 0.02 and norm(grip[:2] - behind) > 0.02:
                return np.array([0.0, 0.0, 1.0, 0.0])  # lift clear of the puck first
            return np.append(_move(np.append(behind, height) - grip), 0.0)
        if grip[2] - obj[2] > 0.008:
            self.phase = "descend"
            return np.append(_move(np.append(behind, obj[2]) - grip), 0.0)
        self.phase = "strike"
        self._u, self._strike_from = u, grip[:2].copy()
        self._a = float(np.clip(np.sqrt((norm(to_goal) + SLIDE_LONG) / SLIDE_COEF), 0.2, 1.0))
        return np.array([*(u * self._a), 0.0, 0.0])

    def _pick(self, grip, obj, goal, width) -> np.ndarray:
        above = obj + np.array([0.0, 0.0, 0.08])
        xy_err = norm(grip[:2] - obj[:2])
        holding = self.phase in ("lift", "carry") and norm(grip - obj) < 0.04
        if self.phase in ("start", "above") and xy_err > 0.01:
            self.phase = "above"
            return np.append(_move(above - grip), 1.0)
        if self.phase in ("start", "above", "descend") and grip[2] - obj[2] > 0.01:
            self.phase = "descend"
            return np.append(_move(obj - grip + np.array([0, 0, 0.0])), 1.0)
        if self.phase in ("start", "above", "descend", "close"):
            self.phase = "close"
            if width > 0.052:  # block is 5 cm wide: closed on it
                return np.array([0.0, 0.0, 0.0, -1.0])
            self.phase = "lift"
        if self.phase == "lift" and not holding and norm(grip - obj) > 0.05:  # dropped it: start again
            self.phase = "above"
            return np.append(_move(above - grip), 1.0)
        if self.phase == "lift" and obj[2] < goal[2] - 0.01 and goal[2] - obj[2] > 0.02:
            return np.append(
                _move(np.array([0.0, 0.0, goal[2] - obj[2]]) + 0.3 * (goal - obj) * [1, 1, 0], limit=0.6), -1.0
            )
        self.phase = "carry"
        return np.append(_move(goal - obj, limit=0.6), -1.0)

    def _push(self, grip, obj, goal) -> np.ndarray:
        to_goal = goal[:2] - obj[:2]
        dist = norm(to_goal)
        u = to_goal / max(dist, 1e-6)
        radius = 0.025 + 0.025
        behind = obj[:2] - u * (radius + 0.015)
        rel = grip[:2] - obj[:2]
        along, lateral = dot(rel, u), dot(rel, [-u[1], u[0]])
        low_z = obj[2]
        aligned = along < -0.02 and abs(lateral) < 0.015 and grip[2] < low_z + 0.02
        if self.phase == "push" and (abs(lateral) > 0.03 or along > -0.01):
            self.phase = "align"
        if self.phase == "push" or (aligned and self.phase == "descend"):
            self.phase = "push"
            speed = np.clip(dist * 4.0, 0.06, 0.5) if self.task == "slide" else np.clip(dist * 8.0, 0.1, 0.6)
            target = obj[:2] - u * (radius - 0.003)  # keep contact, centred on the line
            xy = u * speed + _move(target - grip[:2], gain=8.0, limit=0.3) * np.array([1.0, 1.0]) * 0.5
            return np.array([xy[0], xy[1], (low_z - grip[2]) * GAIN, 0.0])
        if norm(grip[:2] - behind) > 0.012:
            self.phase = "align"
            height = low_z + 0.06
            if norm(grip[:2] - behind) > 0.03 and grip[2] < height - 0.02 and along > -radius:
                return np.append(_move(np.array([0.0, 0.0, height - grip[2]])), 0.0)  # lift clear of the object first
            return np.append(_move(np.append(behind, height) - grip), 0.0)
        self.phase = "descend"
        return np.append(_move(np.append(behind, low_z) - grip), 0.0)
