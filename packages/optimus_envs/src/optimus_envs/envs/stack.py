"""The Stack family as Gymnasium environments."""

from __future__ import annotations

from typing import Any

from optimus_envs.env import OptimusEnv
from optimus_envs.tasks.stack import StackAdaptTask, StackTask

_SHARED_SECTIONS = """
    ## Action Space
    ``control_mode="ee_delta_pose"`` (default, the paper's task-space control):
    ``Box(-1, 1, (7,), float32)`` = ``[dx, dy, dz, drx, dry, drz, gripper]``. Translation
    (world frame) scales to at most 5 cm per step and the axis-angle rotation (world frame)
    to at most 0.5 rad per step; mink differential IK turns the target TCP pose into joint
    targets. ``gripper > 0`` closes the gripper, anything else opens it (binary, as in the
    paper). ``control_mode="joint_delta_position"``: ``Box(-1, 1, (8,), float32)``, seven
    joint deltas (1.0 = one step at the URDF velocity limit) plus the gripper. Control runs
    at 20 Hz over 500 Hz physics; targets are interpolated over the 25 substeps. Finite
    values outside ``[-1, 1]`` are clipped; wrong shapes, NaN/inf or non-numeric actions
    raise ``ValueError`` and leave the state untouched.

    ## Observation Space
    ``obs_type="pixels_agent_pos"`` (default): ``{"pixels": {camera: uint8 (H, W, 3)},
    "agent_pos": float32 (9,)}``. ``agent_pos`` is the TCP position (3, m, world frame),
    TCP quaternion (4, w x y z) and the two finger positions (2, m, 0 closed, 0.04 open).
    ``obs_type="state"``: ``{"agent_pos", "environment_state"}`` where
    ``environment_state`` is float64 ``(7 * n_blocks,)``: for ``cube_0, cube_1, ...`` in order,
    position (3) then quaternion w x y z (4); with ``tcp_relative_state=True`` it is
    ``(10 * n_blocks,)``, followed by each block's position minus the TCP's (3, in the same
    order), as robosuite's object state carries ``gripper_to_cube``.
    ``obs_type="pixels_agent_pos_state"``: all three keys. Cameras: ``front``,
    ``front_wide``, ``wrist``, ``left_shoulder``, ``right_shoulder``, ``overview``.

    ## Rewards
    Sparse: 0 on the step that reaches success, -1 otherwise.

    ## Success Criteria
    Every goal fact ``("On", upper, lower)`` holds physically: ``upper`` touches ``lower``,
    its centre lies over ``lower``'s top face, it lies flat on a face (within 10 degrees),
    its bottom is within 5 mm of ``lower``'s top, and it moves slower than 5 cm/s; and no
    block is pinched between both fingers. ``info["is_success"]`` reports it every step.

    ## Episode Termination
    ``terminated`` on success. ``truncated`` by the registered ``max_episode_steps``
    (3x the longest expert demonstration, room for a retry).

    ## Arguments
    ``gymnasium.make(id, obs_type=..., control_mode=..., camera_names=None,
    image_size=84, render_mode=None, render_size=(480, 640), render_camera="overview",
    tcp_relative_state=False)``. ``camera_names=None`` uses the task's defaults;
    ``image_size`` is an int or ``(height, width)``. ``render_mode="rgb_array"`` renders
    ``render_camera`` at ``render_size`` with shadows and anti-aliasing for videos.
    ``tcp_relative_state=True`` adds the blocks' offsets from the TCP to
    ``environment_state`` (see Observation Space).

    Exact restore: ``env.unwrapped.get_sim_state()`` returns a flat float64 vector and
    ``env.reset(options={"sim_state": s})`` restores it bitwise. ``env.unwrapped.oracle()``
    returns the privileged :class:`~optimus_envs.world_state.WorldState` and
    ``env.unwrapped.collision_world()`` a private model copy for planners.
"""


class StackEnv(OptimusEnv):
    __doc__ = (
        """Stack 2 to 5 blocks in a fixed colour order (``Optimus/Stack-v0`` and up).

    ## Description
    The paper's Stack task (robosuite's block stacking, extended to five blocks and a larger
    area). A Franka Panda faces a table with ``num_blocks`` blocks: the red base block
    ``cube_0`` (5 cm), then green ``cube_1``, blue ``cube_2``, yellow ``cube_3`` and purple
    ``cube_4`` (4 cm each). The goal is the tower red, green, blue, ... from the bottom up.
    Ids: ``Optimus/Stack-v0`` (2 blocks), ``StackThree`` (3), ``StackFour`` (4),
    ``StackFive`` (5). Default cameras: ``front`` and ``wrist`` (paper appendix).

    ## Starting State
    The arm at its fixed home configuration with the gripper open. Block centres uniform
    in a 28 x 28 cm area centred 0.5 m in front of the robot base, footprints never
    overlapping, yaw uniform in [0, 360) degrees. Deterministic given the reset seed.
"""
        + _SHARED_SECTIONS
    )

    def __init__(self, num_blocks: int = 2, **kwargs: Any) -> None:
        super().__init__(StackTask(num_blocks), **kwargs)


class StackAdaptEnv(OptimusEnv):
    __doc__ = (
        """Stack on the target platform; half the time the base block must be moved first.

    ## Description
    The paper's StackAdapt task (``Optimus/StackAdapt-v0``). Two 20 x 20 cm platforms
    stand on the table: the teal target platform ``platform_target`` (right, -y) and the grey
    ``platform_other`` (left, +y). The tower red, green, ... must end on the target
    platform, so the goal adds ``("On", "cube_0", "platform_target")``. Default cameras:
    ``front`` and ``wrist``.

    ## Starting State
    The arm at home with the gripper open. With probability 0.5 the base block starts on
    the target platform (only stacking is needed), otherwise on the other platform (it must
    be carried over first). Every other block starts on a uniformly chosen platform.
    Positions are uniform on the platform (3 cm inside its edges) without overlap, yaw
    uniform in [0, 360) degrees.
"""
        + _SHARED_SECTIONS
    )

    def __init__(self, num_blocks: int = 2, **kwargs: Any) -> None:
        super().__init__(StackAdaptTask(num_blocks), **kwargs)
