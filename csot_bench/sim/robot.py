"""The Panda arm and gripper, built from robosuite's MJCF with only its collision meshes.

robosuite's visual meshes (126,598 faces) render at 39 frames/s per pass at 128² on llvmpipe; the collision
meshes (14,316 faces) render at 242, so the scene renders the collision geometry and drops the visual meshes
before compiling. robosuite's torque motors are replaced by joint position servos with gravity compensation;
`csot_bench.sim.controller` turns end-effector deltas into their targets.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from csot_bench.sim.assets import asset_path

ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
HOME_QPOS = np.array([0.0, 0.0485, 0.0, -2.5317, 0.0, 2.5802, 0.785])
"""Home joint angles (rad): grip site at (-0.10, 0, 0.16) in the table frame, pointing straight down."""
JOINT_KP = np.array([600.0, 600.0, 500.0, 500.0, 250.0, 150.0, 80.0])
"""Position-servo stiffness per arm joint (N m / rad)."""
JOINT_KV = 2.0 * np.sqrt(JOINT_KP) * np.array([0.9, 0.9, 0.7, 0.7, 0.35, 0.25, 0.15])
"""Position-servo damping per arm joint (N m s / rad): close to critical for the link inertias."""
TORQUE_LIMIT = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
"""Franka Panda joint torque limits (N m)."""
FINGER_OPEN = 0.04
"""Finger slide at full opening (m); the gripper's width is twice this."""

WORLD_CONTYPE = 1
"""Collision bit of everything that is not the robot (table, objects): they collide with each other and the robot."""
ROBOT_CONTYPE = 2
"""Collision bit of the robot's geoms: they collide with the world, never with each other."""

ARM_RGBA = {"link0": (0.85, 0.86, 0.88, 1), "link7": (0.25, 0.25, 0.27, 1)}
DEFAULT_ARM_RGBA = (0.92, 0.92, 0.94, 1)
HAND_RGBA = (0.96, 0.96, 0.97, 1)
FINGER_RGBA = (0.3, 0.3, 0.32, 1)


def _strip_visuals(path: str) -> ET.Element:
    """Parse robosuite MJCF at `path`, keeping collision geometry only (visual geoms are in group 1)."""
    root = ET.parse(path).getroot()
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag == "geom" and child.get("group") == "1":
                parent.remove(child)
            elif child.tag in ("site", "camera") and child.get("name") in ("robotview", "ee_x", "ee_y", "ee_z"):
                parent.remove(child)
    asset = root.find("asset")
    used = {g.get("mesh") for g in root.iter("geom")}
    for elem in list(asset):
        if elem.tag == "material" or (elem.tag == "mesh" and elem.get("name") not in used):
            asset.remove(elem)
    for tag in ("actuator", "sensor"):
        for elem in root.findall(tag):
            root.remove(elem)
    return root


def _absolute_mesh_files(root: ET.Element, folder: str) -> None:
    for mesh in root.iter("mesh"):
        mesh.set("file", asset_path(folder, mesh.get("file")))


def panda_spec() -> mujoco.MjSpec:
    """A fresh MjSpec of the Panda arm with the Panda gripper attached at its hand.

    Body, joint and geom names are robosuite's: `link0`..`link7`, `right_hand`, `eef` (the grip site's body),
    `leftfinger`, `rightfinger`; the wrist camera is `eye_in_hand`.
    """
    arm = _strip_visuals(asset_path("robots", "panda", "robot.xml"))
    _absolute_mesh_files(arm, "robots/panda")
    hand = _strip_visuals(asset_path("grippers", "panda_gripper.xml"))
    _absolute_mesh_files(hand, "grippers")
    arm_spec = mujoco.MjSpec.from_string(ET.tostring(arm, encoding="unicode"))
    hand_spec = mujoco.MjSpec.from_string(ET.tostring(hand, encoding="unicode"))

    for geom in arm_spec.geoms:
        body = geom.parent.name
        geom.rgba = ARM_RGBA.get(body, DEFAULT_ARM_RGBA)
    for geom in hand_spec.geoms:
        geom.rgba = FINGER_RGBA if "finger" in geom.name else HAND_RGBA
    for geom in arm_spec.geoms + hand_spec.geoms:  # robot collides with the world (bit 1), never with itself
        geom.contype, geom.conaffinity = ROBOT_CONTYPE, WORLD_CONTYPE
    for body in arm_spec.bodies + hand_spec.bodies:
        body.gravcomp = 1.0
    for joint in arm_spec.joints:
        joint.armature = 0.1
    for name in ("finger_joint1", "finger_joint2"):
        joint = hand_spec.joint(name)
        joint.damping = 20.0
        joint.armature = 0.05
        joint.frictionloss = 0.1

    frame = arm_spec.body("right_hand").add_frame()
    frame.attach_body(hand_spec.body("right_gripper"), "", "")

    for name, kp, kv, limit in zip(ARM_JOINTS, JOINT_KP, JOINT_KV, TORQUE_LIMIT):
        act = arm_spec.add_actuator(name=f"servo_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = kp
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, -kp, -kv]
        act.ctrllimited = True
        act.ctrlrange = arm_spec.joint(name).range
        act.forcelimited = True
        act.forcerange = [-limit, limit]
    for name, sign in (("finger_joint1", 1.0), ("finger_joint2", -1.0)):
        act = arm_spec.add_actuator(name=f"servo_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = 400.0
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm[:3] = [0.0, -400.0, -30.0]
        act.ctrllimited = True
        act.ctrlrange = sorted([0.0, sign * FINGER_OPEN])
        act.forcelimited = True
        act.forcerange = [-40.0, 40.0]
    return arm_spec
