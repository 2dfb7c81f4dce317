"""The PickPlace family as Gymnasium environments."""

from __future__ import annotations

from typing import Any

from optimus_envs.env import OptimusEnv
from optimus_envs.tasks.pick_place import MultiPickPlaceTask, PickPlaceBinsTask, PickPlaceTask

_SHARED_SECTIONS = """
    ## Action Space
    As every Optimus env. ``control_mode="ee_delta_pose"`` (default):
    ``Box(-1, 1, (7,), float32)`` = ``[dx, dy, dz, drx, dry, drz, gripper]``, translation up
    to 5 cm and rotation up to 0.5 rad per 20 Hz step (world frame), ``gripper > 0``
    closes (a constant ~70 N squeeze), anything else opens. ``control_mode=
    "joint_delta_position"``: ``Box(-1, 1, (8,), float32)``. Wrong shapes and NaN/inf raise
    ``ValueError``; finite values outside ``[-1, 1]`` are clipped.

    ## Observation Space
    ``obs_type="pixels_agent_pos"`` (default): ``{"pixels": {camera: uint8 (H, W, 3)},
    "agent_pos": float32 (9,)}`` (TCP position, TCP quaternion w x y z, two finger
    positions). ``obs_type="state"``: ``{"agent_pos", "environment_state"}`` where
    ``environment_state`` is float64 ``(7 * n_objects,)``: per object in the documented
    order, the object frame's position (3; its origin is the centre of the mesh's
    footprint at its lowest point when upright) and quaternion w x y z (4); with
    ``tcp_relative_state=True`` it is ``(10 * n_objects,)``, followed by each object's
    position minus the TCP's (3, in the same order).
    ``obs_type="pixels_agent_pos_state"``: all three. Default cameras: ``front_wide`` (the
    ``front`` view widened to take in every platform and bin, as the paper picks a view
    per task) and ``wrist``; ``front``, ``left_shoulder``, ``right_shoulder`` and
    ``overview`` are available.

    ## Rewards
    Sparse: 0 on the step that reaches success, -1 otherwise.

    ## Success Criteria
    Every goal fact ``("On", object, support)`` holds physically: the object touches the
    support (a platform, or a bin's floor), its centre of mass lies over the support's top
    face, it moves slower than 5 cm/s, and the gripper pinches nothing. Any resting pose
    counts ("anywhere on the target platform", paper appendix).

    ## Episode Termination
    ``terminated`` on success; ``truncated`` by the registered ``max_episode_steps``.

    ## Arguments
    ``gymnasium.make(id, obs_type=..., control_mode=..., camera_names=None,
    image_size=84, render_mode=None, render_size=(480, 640), render_camera="overview",
    tcp_relative_state=False)``.

    ``env.unwrapped.oracle()`` gives each object's
    :class:`~optimus_envs.world_state.MeshGeometry`: mesh, convex parts and validated grasps.
"""


class PickPlaceEnv(OptimusEnv):
    __doc__ = (
        """Move a household object from the left platform to the right platform.

    The episode's object is one MuJoCo model per library object, compiled on first use.
    ``env.unwrapped.variant`` is its index in the set and ``env.unwrapped.task.library_names``
    the set; ``get_sim_state()`` ends with that index so ``reset(options={"sim_state": s})``
    restores the right object.

    ## Description
    The paper's PickPlace task with objects of the Optimus household library (72
    procedural objects in 18 categories standing in for the paper's ShapeNet selection;
    real ShapeNet + ACRONYM objects are used instead when ``OPTIMUS_SHAPENET_DIR`` and
    ``OPTIMUS_ACRONYM_DIR`` are set). Two 25 x 25 cm platforms, 3 cm tall, stand on the
    table 0.5 m in front of the robot, their centres 0.5 m apart: the grey
    ``platform_left`` (+y) and the teal ``platform_right`` (-y). Ids:
    ``Optimus/PickPlace-1-v0`` (always the same mug), ``Optimus/PickPlace-19-v0`` and
    ``Optimus/PickPlace-72-v0`` (an object drawn uniformly from the named set per episode).

    ## Starting State
    The arm at home with the gripper open. The episode's object stands upright on the left
    platform at a uniform position that keeps its footprint on the platform, with a
    uniform yaw, and settles for 0.1 s. Deterministic given the reset seed (which also
    draws the object).
"""
        + _SHARED_SECTIONS
    )

    def __init__(self, object_set: str = "1", **kwargs: Any) -> None:
        super().__init__(PickPlaceTask(object_set), **kwargs)


class MultiPickPlaceEnv(OptimusEnv):
    __doc__ = (
        """Put two to four household objects into their own bins.

    ## Description
    The paper's multi-step PickPlace tasks. Up to four library objects, a basket
    (``basket``), a vase (``vase``), a fridge magnet (``magnet``) and a cup (``cup``),
    stand on their own 15 x 15 cm grey platforms ``platform_0..3`` on the robot's left
    (+y); each goes into its own 20 x 20 cm bin ``bin_0..3`` (5 cm walls) on the right.
    ``Optimus/PickPlaceTwo-v0`` uses the basket and vase, ``PickPlaceThree`` adds the
    magnet, ``PickPlaceFour`` the cup. The goal is ``("On", role, "bin_k")`` for object k;
    ``environment_state`` follows that order.

    ## Starting State
    The arm at home with the gripper open. Each object stands upright on its platform at
    a uniform position and yaw that keep its footprint on the platform (objects larger
    than their platform, such as the basket, are centred and overhang), then settles.
"""
        + _SHARED_SECTIONS
    )

    def __init__(self, num_objects: int = 2, **kwargs: Any) -> None:
        super().__init__(MultiPickPlaceTask(num_objects), **kwargs)


class PickPlaceBinsEnv(OptimusEnv):
    __doc__ = (
        """Sort four groceries from one bin into four bins (robosuite's PickPlace).

    ## Description
    The analogue of robosuite's PickPlace, the paper's comparison with Guided TAMP. A milk
    carton (``milk_carton``), a soda can (``soda_can``), a cereal box (``cereal_box``) and a
    bread loaf (``bread``) start together in the 38 x 34 cm source bin ``bin_source`` on the
    robot's left; each goes into its own 22 x 22 cm bin ``bin_0..3`` on the right, in that
    order (``Optimus/PickPlaceBins-v0``).

    ## Starting State
    The arm at home with the gripper open. The four objects stand upright in the source
    bin at uniform positions and yaws whose footprint rectangles neither overlap (1 cm
    apart) nor cross the bin's walls, then settle.
"""
        + _SHARED_SECTIONS
    )

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(PickPlaceBinsTask(), **kwargs)
