"""A library object as a MuJoCo body: its visual mesh and one convex geom per CoACD part.

Scenes (:mod:`optimus_envs.scene.builder`) and the object pipeline's own simulations
(grasp validation, settling) add objects the same way, through :func:`add_mesh_object`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.decomposition import ConvexDecomposition

# Geom group shared by the objects and fixed scene boxes: both collide and are rendered.
SCENE_GROUP = 0
# Convex collision parts of mesh objects: they collide but are hidden (MuJoCo's default
# visualisation shows groups 0-2), the visual mesh shows instead.
HIDDEN_COLLISION_GROUP = 3


def add_mesh_object(
    spec: mujoco.MjSpec,
    name: str,
    asset: ObjectAsset,
    decomposition: ConvexDecomposition,
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsBody:
    """A free-floating mesh object: its visual mesh, and one convex geom per CoACD part.

    The parts share the object's mass in proportion to their volume, so the body's mass
    is the solid's even where CoACD's hulls overlap slightly.
    """
    body = spec.worldbody.add_body(name=name)
    body.add_freejoint(name=f"{name}_joint")
    spec.add_mesh(
        name=f"{name}_visual",
        uservert=np.asarray(asset.mesh.vertices, np.float32).ravel().tolist(),
        userface=np.asarray(asset.mesh.faces, np.int32).ravel().tolist(),
    )
    body.add_geom(
        name=f"{name}_visual",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=f"{name}_visual",
        rgba=list(rgba),
        contype=0,
        conaffinity=0,
        density=0.0,
        group=SCENE_GROUP,
    )
    volumes = np.array([hull.volume for hull in decomposition.hulls()])
    for index, (part, volume) in enumerate(zip(decomposition.parts, volumes, strict=True)):
        spec.add_mesh(name=f"{name}_part{index}", uservert=part.ravel().tolist())
        body.add_geom(
            name=f"{name}_part{index}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"{name}_part{index}",
            rgba=list(rgba),
            mass=asset.mass * float(volume / volumes.sum()),
            friction=[asset.material.friction, 0.005, 0.0001],
            condim=4,
            group=HIDDEN_COLLISION_GROUP,
        )
    return body
