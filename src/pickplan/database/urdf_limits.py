"""An arm's joint names and limits read straight from its URDF (no kinematics library): what a
database loaded from files needs to know of its robot. The chain runs from the tool frame's
link up to the root, its movable joints in order from the root, as the robot model has them."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from pickplan.errors import InputError
from pickplan.scene.cell import LoadedCell


@dataclass(frozen=True)
class ArmLimits:
    robot: str
    controller: str
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray


def arm_limits(loaded: LoadedCell) -> dict[str, ArmLimits]:
    """Per arm of the cell: its chain's joint names, position and velocity limits."""
    arms = {}
    for robot in loaded.cell.robots:
        path = loaded.resolve(robot.urdf)
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as exc:
            raise InputError(f"{path}: cannot read the URDF ({exc})") from None
        except RecursionError:
            raise InputError(f"{path}: nested too deeply") from None
        joints = {j.find("child").get("link"): j for j in root.iter("joint")}  # by child link
        for spec in robot.arms:
            chain, link = [], spec.tool_frame.removeprefix(robot.prefix)
            while link in joints:
                joint = joints[link]
                if joint.get("type") != "fixed":
                    chain.append(joint)
                link = joint.find("parent").get("link")
            chain.reverse()
            limits = [j.find("limit") for j in chain]
            arms[spec.name] = ArmLimits(
                robot=robot.name,
                controller=spec.controller,
                joint_names=tuple(robot.prefix + j.get("name") for j in chain),
                lower=np.array([float(lim.get("lower")) for lim in limits]),
                upper=np.array([float(lim.get("upper")) for lim in limits]),
                velocity=np.array([float(lim.get("velocity")) for lim in limits]),
            )
    return arms
