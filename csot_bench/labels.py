"""Fixed labels of the observation contract: mask values and the proprioception layout.

These are part of the released benchmark: changing them is a new `-vN` of every env id.
"""

from __future__ import annotations

MASK_LABELS: dict[int, str] = {
    0: "background",
    1: "arm",
    2: "hand",
    3: "target",
    4: "reference",
    5: "distractor",
}
"""Value -> meaning of every per-camera label mask (uint8). `hand` is the gripper (palm and fingers);
`reference` is the receptacle or reference object of the instruction; `distractor` is any other object."""

BACKGROUND, ARM, HAND, TARGET, REFERENCE, DISTRACTOR = range(6)

PROPRIO_LAYOUT: dict[str, slice] = {
    "ee_pos": slice(0, 3),  # end-effector (grip site) position in the world frame, metres
    "ee_quat": slice(3, 7),  # end-effector orientation, unit quaternion (w, x, y, z), world frame
    "gripper_width": slice(7, 8),  # distance between the fingers, metres (0 closed .. 0.08 open)
    "joint_pos": slice(8, 15),  # the seven arm joint angles, radians
}
PROPRIO_DIM = 15

CAMERAS = ("agentview", "wrist", "sideview")
"""Cameras an env can render; the default is the first two (third-person and wrist)."""
DEFAULT_CAMERAS = ("agentview", "wrist")

ACTION_DIM = 7
"""Action: end-effector delta (dx, dy, dz) in [-1, 1] x 0.03 m, rotation (rx, ry, rz) in [-1, 1] x 0.25 rad
(axis-angle, world frame), gripper in [-1, 1] (-1 open, +1 closed)."""
