"""A scripted pick-and-place policy that reads the oracle: the README's demo and a test aid.

This is *not* the TAMP expert (that lives in ``optimus_tamp`` and plans collision-free
motions). It servoes the TCP through straight-line Cartesian waypoints above each block,
which is enough to stack blocks on an uncluttered table and to exercise the controller,
the grasp physics and the success predicate end to end.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import mink
import numpy as np

from optimus_envs.env import OptimusEnv
from optimus_envs.errors import InvalidInputError
from optimus_envs.tasks.predicates import rests_on
from optimus_envs.world_state import WorldState


def rotation_to_axis_angle(rotation: np.ndarray) -> np.ndarray:
    """The axis-angle vector (rad) of a rotation matrix."""
    return mink.SO3.from_matrix(rotation).log()


def yaw_rotation(yaw: float) -> np.ndarray:
    """Top-down grasp orientation: TCP z pointing down, fingers across ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def delta_pose_action(
    env: OptimusEnv,
    position: np.ndarray,
    rotation: np.ndarray,
    gripper: float,
    max_translation: float = 0.05,
    max_rotation: float = 0.5,
) -> np.ndarray:
    """The ``ee_delta_pose`` action that moves the TCP towards a pose, saturating at 1."""
    tcp = env.index.tcp_body
    current_position = env.data.xpos[tcp]
    current_rotation = env.data.xmat[tcp].reshape(3, 3)
    translation = (position - current_position) / max_translation
    norm = np.linalg.norm(translation)
    if norm > 1.0:
        translation /= norm
    rot = rotation_to_axis_angle(rotation @ current_rotation.T) / max_rotation
    norm = np.linalg.norm(rot)
    if norm > 1.0:
        rot /= norm
    return np.concatenate([translation, rot, [gripper]]).astype(np.float32)


@dataclass(frozen=True)
class Waypoint:
    position: np.ndarray
    rotation: np.ndarray
    gripper: float
    tolerance: float = 0.004  # m
    hold_steps: int = 0  # extra steps at the waypoint (grasp and release stalls)


def _grasp_yaw(block_quat: np.ndarray, current_yaw: float) -> float:
    """The block face yaw (mod 90 degrees) closest to ``current_yaw``."""
    w, _, _, z = block_quat
    block_yaw = 2.0 * np.arctan2(z, w)
    offsets = (block_yaw - current_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4
    return current_yaw + offsets


def _free_spot(world: WorldState, obj: str, support: str) -> np.ndarray:
    """The point of a 5x5 grid on ``support`` farthest from every other object."""
    surface = world.surface(support)
    (cx, cy), (hx, hy) = surface.pose.position[:2], surface.half_extents[:2] * 0.6
    grid = np.stack(
        np.meshgrid(np.linspace(cx - hx, cx + hx, 5), np.linspace(cy - hy, cy + hy, 5)), -1
    ).reshape(-1, 2)
    others = [o.pose.position[:2] for o in world.objects if o.name != obj]
    if not others:
        return np.array([cx, cy])
    clearance = np.min([np.linalg.norm(grid - p, axis=1) for p in others], axis=0)
    return grid[np.argmax(clearance)]


def pick_and_place_waypoints(
    world: WorldState, obj: str, support: str, clearance: float = 0.12, stall_steps: int = 5
) -> list[Waypoint]:
    """Straight-line waypoints to pick ``obj`` and put it on ``support`` (object or surface)."""
    block = world.object(obj)
    grasp_pos = block.pose.position.copy()
    tcp_rot = world.robot.eef_pose.rotation_matrix()
    current_yaw = float(np.arctan2(tcp_rot[1, 0], tcp_rot[0, 0]))
    pick_rot = yaw_rotation(_grasp_yaw(block.pose.quaternion, current_yaw))
    if support in {o.name for o in world.objects}:
        base = world.object(support)
        top_z = base.pose.position[2] + base.geometry.half_extents[2]
        place_xy = base.pose.position[:2]
        place_rot = yaw_rotation(_grasp_yaw(base.pose.quaternion, current_yaw))
    else:
        surface = world.surface(support)
        top_z = surface.top_z
        place_xy = _free_spot(world, obj, support)
        place_rot = pick_rot
    place_pos = np.array([*place_xy, top_z + block.geometry.half_extents[2] + 0.004])
    up = np.array([0.0, 0.0, clearance])
    lift = max(grasp_pos[2], place_pos[2]) + clearance
    return [
        Waypoint(np.array([*grasp_pos[:2], lift]), pick_rot, -1.0, tolerance=0.01),
        Waypoint(grasp_pos, pick_rot, -1.0),
        Waypoint(grasp_pos, pick_rot, 1.0, tolerance=0.01, hold_steps=stall_steps),
        Waypoint(grasp_pos + up, pick_rot, 1.0, tolerance=0.01),
        Waypoint(np.array([*place_xy, lift]), place_rot, 1.0, tolerance=0.01),
        Waypoint(place_pos, place_rot, 1.0, tolerance=0.003),
        Waypoint(place_pos, place_rot, -1.0, tolerance=0.01, hold_steps=stall_steps),
        Waypoint(place_pos + up, place_rot, -1.0, tolerance=0.02),
    ]


def waypoint_actions(
    env: OptimusEnv, waypoints: list[Waypoint], max_steps_per_waypoint: int = 60
) -> Iterator[np.ndarray]:
    """Yield actions that visit ``waypoints`` in turn, holding at each for its stall."""
    for waypoint in waypoints:
        for _ in range(max_steps_per_waypoint):
            tcp = env.data.xpos[env.index.tcp_body]
            if np.linalg.norm(tcp - waypoint.position) < waypoint.tolerance:
                break
            yield delta_pose_action(env, waypoint.position, waypoint.rotation, waypoint.gripper)
        for _ in range(waypoint.hold_steps):
            yield delta_pose_action(env, waypoint.position, waypoint.rotation, waypoint.gripper)


def scripted_stack_actions(
    env: OptimusEnv, max_steps_per_waypoint: int = 60
) -> Iterator[np.ndarray]:
    """Yield ``ee_delta_pose`` actions that solve a Stack-family goal by pick and place.

    The goal's ``On`` facts are achieved in order (base block first for StackAdapt);
    facts that already hold are skipped.
    """
    if env.control_mode != "ee_delta_pose":
        raise InvalidInputError("The scripted policy emits ee_delta_pose actions.")
    for fact in env.task.goal():
        _, obj, support = fact
        if rests_on(env.model, env.data, env.index, obj, support):
            continue
        waypoints = pick_and_place_waypoints(env.oracle(), obj, support)
        yield from waypoint_actions(env, waypoints, max_steps_per_waypoint)
