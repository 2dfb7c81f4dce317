"""The Shelf family as Gymnasium environments."""

from __future__ import annotations

from typing import Any

from optimus_envs.env import OptimusEnv
from optimus_envs.tasks.shelf import HELD_OUT_SIZES, ShelfPickTask, ShelfReceptacleTask

_SHARED_SECTIONS = """
    ## Action Space
    As every Optimus env. ``control_mode="ee_delta_pose"`` (default):
    ``Box(-1, 1, (7,), float32)`` = ``[dx, dy, dz, drx, dry, drz, gripper]``, translation up
    to 5 cm and rotation up to 0.5 rad per 20 Hz step (world frame), ``gripper > 0``
    closes, anything else opens. ``control_mode="joint_delta_position"``:
    ``Box(-1, 1, (8,), float32)``. Wrong shapes and NaN/inf raise ``ValueError``; finite
    values outside ``[-1, 1]`` are clipped. ``docs/envs.md`` lists every index.

    ## Observation Space
    ``obs_type="pixels_agent_pos"`` (default): ``{"pixels": {camera: uint8 (H, W, 3)},
    "agent_pos": float32 (9,)}`` (TCP position, TCP quaternion w x y z, two finger
    positions). ``obs_type="state"``: ``{"agent_pos", "environment_state"}``, where
    ``environment_state`` is float64: the object's position (3; its frame's origin is the
    centre of the mesh's footprint at its lowest point when upright) and quaternion w x y
    z (4); with ``tcp_relative_state=True`` the object's position minus the TCP's (3)
    follows; {receptacle}``obs_type="pixels_agent_pos_state"``: all three. Default
    cameras, as the paper's Shelf: ``shelf_left`` and ``shelf_right`` (shoulder views in
    front of the shelf's open face, each seeing both the bottom and the middle rung) and
    ``wrist``.

    ## Rewards
    Sparse: 0 on the step that reaches success, -1 otherwise.

    ## Success Criteria
    ``("On", "object", "rung_middle")`` holds physically: the object touches the middle
    rung, its centre of mass lies over the rung's top face, it moves slower than 5 cm/s,
    it touches no other rung (an object lying across two rungs fails), and the gripper
    pinches nothing.

    ## Episode Termination
    ``terminated`` on success; ``truncated`` by the registered ``max_episode_steps``.

    ## Arguments
    ``gymnasium.make(id, obs_type=..., control_mode=..., camera_names=None,
    image_size=84, render_mode=None, render_size=(480, 640), render_camera="overview",
    tcp_relative_state=False)``.

    ``env.unwrapped.oracle()`` gives the object's
    :class:`~optimus_envs.world_state.MeshGeometry` with both its grasp sets (from above,
    and the shelf set that approaches horizontally), and the rungs as surfaces with their
    ``clearance_above``; the walls and the back panel are in ``collision_world()``.
"""


class ShelfPickEnv(OptimusEnv):
    __doc__ = """Move a household object from the bottom rung of a shelf to the middle rung.

    ## Description
    The paper's Shelf task. A shelf 1 m tall stands on the table, its open face towards
    the robot 0.55 m ahead of its base (clear of the arm at its home pose): three rungs
    (``rung_bottom``, ``rung_middle``, ``rung_top``) 0.5 m wide and 0.25 m deep, 0.31 m
    apart, between two side walls and in front of a back panel. A hand from above cannot
    enter between two rungs, so the object must be grasped from the side, withdrawn
    horizontally, raised outside the shelf and pushed in onto the middle rung. Ids:
    ``Optimus/ShelfPick-1-v0`` (always the same object), ``Optimus/ShelfPick-19-v0`` and
    ``Optimus/ShelfPick-72-v0`` (an object drawn per episode from the named shelf set,
    ``optimus_envs.objects.catalog.SHELF_OBJECT_SETS``: objects whose shelf grasps held
    in validation). The episode's
    object is one MuJoCo model per library object; with more than one object,
    ``get_sim_state()`` ends with its index, so a restore brings back the right object.

    ## Starting State
    The arm at home with the gripper open. The object stands upright on the bottom rung at
    a uniform position and yaw, its footprint 1 cm inside the rung's edges and its centre
    at least 0.113 m from the side walls (a hand from the front spans 0.103 m either side
    of it), and settles for 0.1 s. Deterministic given the reset seed.
""" + _SHARED_SECTIONS.replace("{receptacle}", "")

    def __init__(self, object_set: str = "1", **kwargs: Any) -> None:
        super().__init__(ShelfPickTask(object_set), **kwargs)


class ShelfReceptacleEnv(OptimusEnv):
    __doc__ = (
        """ShelfPick-1 on a shelf whose height and rung sizes change every episode.

    ## Description
    The paper's ShelfReceptacle task: the same object and goal as ``ShelfPick-1``, with
    the shelf's height drawn in 0.8-1.0 m and its rungs' width in 0.5-0.75 m and depth in
    0.25-0.4 m (the paper's "rungs: (.5x.25m - .4x.75m)" read as width x depth from
    0.5 x 0.25 to 0.75 x 0.4: read literally, a 0.75 m deep rung's back half is out of the
    Panda's reach). The rungs divide the height evenly. ``env.unwrapped.scene_parameters``
    is ``[height, width, depth]``; it ends ``get_sim_state()`` (a restore rebuilds the
    same shelf exactly) and ``environment_state`` (a state-based policy sees the
    receptacle), and the oracle's surfaces carry the rungs' sizes.

    ## Held-out receptacles
    """
        + ", ".join(f"{s.height} x {s.width} x {s.depth} m" for s in HELD_OUT_SIZES)
        + """ (height x width x depth) are reserved for evaluation: the kwarg
    ``receptacle_split="eval"`` (or the reset option ``{"receptacle_split": "eval"}``)
    draws one of them per episode; the default, ``"train"``, draws uniformly in the
    ranges and rejects any size within 2 cm of a held-out one in every dimension, so
    data generation never sees them.

    ## Starting State
    As ``ShelfPick-1``: the object upright at a uniform position and yaw on the bottom
    rung, within its front 0.25 m on a deeper shelf (the arm's horizontal reach ends
    short of a 0.4 m deep rung's back). The reset seed draws the shelf's sizes first,
    then the placement.
"""
        + _SHARED_SECTIONS.replace(
            "{receptacle}", "then the shelf's height, width and depth (3, m).\n    "
        )
    )

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(ShelfReceptacleTask(), **kwargs)
