"""The planner's view of the scene: static geometry plus a private collision world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimus_envs.planning import FINGER_OPEN, BoxGeometry, CollisionWorld, WorldState
from optimus_tamp.errors import InvalidInputError
from optimus_tamp.geometry.grasps import Grasp
from optimus_tamp.geometry.kinematics import PandaKinematics
from optimus_tamp.geometry.placements import SupportGeometry
from optimus_tamp.geometry.transforms import matrix_to_quat


@dataclass
class SceneState:
    """Where everything is at one point of a plan being bound."""

    object_poses: dict[str, np.ndarray]
    supports: dict[str, str | None]
    pose_names: dict[str, str]  # each object's symbolic pose (real or placeholder)
    held: tuple[str, Grasp] | None
    conf: np.ndarray

    def copy(self) -> SceneState:
        return SceneState(
            {k: v.copy() for k, v in self.object_poses.items()},
            dict(self.supports),
            dict(self.pose_names),
            self.held,
            self.conf.copy(),
        )


class PlanningScene:
    """Kinematics, object and surface geometry, and the collision world to pose them in."""

    def __init__(self, world: WorldState, collision_world: CollisionWorld) -> None:
        robot = world.robot
        self.kinematics = PandaKinematics.from_robot_state(robot)
        self.lower, self.upper = robot.joint_lower.copy(), robot.joint_upper.copy()
        self.velocity_limits = robot.velocity_limits.copy()
        self.geometries = {o.name: o.geometry for o in world.objects}
        self.surfaces = {
            s.name: SupportGeometry(s.name, s.pose.matrix(), s.half_extents.copy(), False)
            for s in world.surfaces
        }
        # Supports with a board above them (shelf rungs): reached from the side.
        self.covered = {s.name for s in world.surfaces if s.clearance_above is not None}
        self.collision_world = collision_world

    def support_geometry(self, name: str, state: SceneState) -> SupportGeometry:
        if name in self.surfaces:
            return self.surfaces[name]
        geometry = self.geometries[name]
        if not isinstance(geometry, BoxGeometry):
            raise InvalidInputError(
                f"{name} is a mesh object; only blocks and surfaces are supports."
            )
        return SupportGeometry(name, state.object_poses[name], geometry.half_extents.copy(), True)

    def configure(self, state: SceneState, conf: np.ndarray | None = None) -> CollisionWorld:
        """Pose the collision world as ``state`` (arm at ``conf`` or ``state.conf``)."""
        world = self.collision_world
        world.detach()
        world.set_arm_q(state.conf if conf is None else conf)
        for name, pose in state.object_poses.items():
            if state.held is None or state.held[0] != name:
                world.set_object_pose(name, pose[:3, 3], matrix_to_quat(pose[:3, :3]))
        if state.held is None:
            world.set_finger_q(FINGER_OPEN)
        else:
            name, grasp = state.held
            tcp = world.tcp_pose().matrix()
            pose = tcp @ np.linalg.inv(grasp.tcp_in_object)
            world.set_object_pose(name, pose[:3, 3], matrix_to_quat(pose[:3, :3]))
            world.set_finger_q(min(FINGER_OPEN, grasp.width / 2))
            world.attach(name)
        return world
