"""Add scene elements to a :class:`mujoco.MjSpec`."""

from __future__ import annotations

import mujoco
import numpy as np

from optimus_envs.errors import InvalidInputError
from optimus_envs.objects.mjspec import SCENE_GROUP, add_mesh_object
from optimus_envs.scene.elements import BoxObjectSpec, CameraSpec, FixedBoxSpec, MeshObjectSpec


def _look_at_quat(pos: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Quaternion of a MuJoCo camera (looking down its -z, y up) at ``pos`` facing ``target``."""
    backward = pos - target
    backward /= np.linalg.norm(backward)
    right = np.cross(up, backward)
    if np.linalg.norm(right) < 1e-9:  # Looking straight along ``up``: pick any right.
        right = np.cross(np.array([0.0, 1.0, 0.0]), backward)
    right /= np.linalg.norm(right)
    cam_up = np.cross(backward, right)
    rotation = np.column_stack([right, cam_up, backward])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.flatten())
    return quat


def add_camera(spec: mujoco.MjSpec, camera: CameraSpec) -> None:
    parent = spec.worldbody if camera.body is None else spec.body(camera.body)
    if parent is None:
        raise InvalidInputError(
            f"Camera {camera.name!r} is mounted on unknown body {camera.body!r}."
        )
    # A body camera's "up" is the body's -x, so the wrist view is upright when the hand
    # points down with its x axis forward; world cameras use world z.
    up = np.array([0.0, 0.0, 1.0]) if camera.body is None else np.array([-1.0, 0.0, 0.0])
    quat = _look_at_quat(np.asarray(camera.pos, float), np.asarray(camera.target, float), up)
    parent.add_camera(name=camera.name, pos=list(camera.pos), quat=list(quat), fovy=camera.fovy)


def add_fixed_box(spec: mujoco.MjSpec, box: FixedBoxSpec) -> None:
    spec.worldbody.add_geom(
        name=box.name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=list(box.center),
        size=list(box.half_extents),
        rgba=list(box.rgba),
        group=SCENE_GROUP,
    )


def add_table_legs(spec: mujoco.MjSpec, table: FixedBoxSpec, radius: float = 0.025) -> None:
    """Visual-only legs under a table top; nothing is ever planned below the top."""
    (cx, cy, _), (hx, hy, hz) = table.center, table.half_extents
    bottom = table.center[2] - hz
    for sx in (-1, 1):
        for sy in (-1, 1):
            spec.worldbody.add_geom(
                name=f"{table.name}_leg_{sx:+d}{sy:+d}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                pos=[cx + sx * (hx - 2 * radius), cy + sy * (hy - 2 * radius), bottom / 2],
                size=[radius, bottom / 2, 0.0],
                rgba=[0.35, 0.3, 0.26, 1.0],
                contype=0,
                conaffinity=0,
                group=SCENE_GROUP,
            )


def add_box_object(spec: mujoco.MjSpec, obj: BoxObjectSpec) -> None:
    """A free-floating box; its pose is set by the task at reset."""
    body = spec.worldbody.add_body(name=obj.name)
    body.add_freejoint(name=f"{obj.name}_joint")
    body.add_geom(
        name=obj.name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(obj.half_extents),
        rgba=list(obj.rgba),
        mass=obj.mass,
        friction=list(obj.friction),
        condim=4,
        group=SCENE_GROUP,
    )


def add_object(spec: mujoco.MjSpec, obj: BoxObjectSpec | MeshObjectSpec) -> None:
    if isinstance(obj, MeshObjectSpec):
        add_mesh_object(spec, obj.name, obj.asset, obj.decomposition, obj.colour)
    else:
        add_box_object(spec, obj)


def add_environment(spec: mujoco.MjSpec, offscreen_size: tuple[int, int]) -> None:
    """Floor, lights and render-buffer settings common to every task."""
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.75, 0.82, 0.9],
        rgb2=[0.3, 0.35, 0.42],
        width=64,
        height=64,
    )
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.1],
        rgba=[0.5, 0.52, 0.55, 1.0],
        group=SCENE_GROUP,
        # Objects knocked off the table hit the floor at 4 m/s; MuJoCo's default soft
        # contact (0.02 s) let a cereal box sink 3 cm into it. Priority makes the floor's
        # stiff setting win over the object's.
        solref=[0.004, 1.0],
        priority=2,
    )
    spec.worldbody.add_light(
        name="sun",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[0.5, -0.5, 3.0],
        dir=[-0.2, 0.25, -1.0],
        diffuse=[0.6, 0.6, 0.6],
        specular=[0.1, 0.1, 0.1],
        castshadow=True,
    )
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    height, width = offscreen_size
    spec.visual.global_.offwidth = max(width, 640)
    spec.visual.global_.offheight = max(height, 480)
