"""The Gymnasium environment shared by every task: robot, control, observations, oracle."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from optimus_envs.assets.panda_files import panda_urdf_path
from optimus_envs.collision_world import CollisionWorld
from optimus_envs.control.ee_delta_pose import EEDeltaPoseController
from optimus_envs.control.gripper import GripperRamp
from optimus_envs.control.joint_delta_position import JointDeltaPositionController
from optimus_envs.control.joint_servo import JointTargetInterpolator
from optimus_envs.errors import InvalidInputError, OptimusEnvError
from optimus_envs.planning import ActionScales
from optimus_envs.rendering import CameraRenderer
from optimus_envs.robot import panda
from optimus_envs.scene.builder import (
    add_camera,
    add_environment,
    add_fixed_box,
    add_object,
    add_table_legs,
)
from optimus_envs.scene.elements import BoxObjectSpec, MeshObjectSpec, ObjectSpec
from optimus_envs.scene.index import SceneIndex
from optimus_envs.scene.layout import CAMERAS, PEDESTAL, ROBOT_BASE_POS, TABLE
from optimus_envs.tasks.base import Task
from optimus_envs.tasks.predicates import goal_reached, held_objects
from optimus_envs.world_state import (
    BoxGeometry,
    MeshGeometry,
    MovableObject,
    ObjectGeometry,
    Pose,
    RobotState,
    Surface,
    WorldState,
)

ObsType = Literal["pixels_agent_pos", "state", "pixels_agent_pos_state"]
ControlMode = Literal["ee_delta_pose", "joint_delta_position"]
OBS_TYPES: tuple[str, ...] = ("pixels_agent_pos", "state", "pixels_agent_pos_state")
CONTROL_MODES: tuple[str, ...] = ("ee_delta_pose", "joint_delta_position")

PHYSICS_DT = 0.002
CONTROL_HZ = 20
NUM_SUBSTEPS = round(1.0 / (CONTROL_HZ * PHYSICS_DT))  # 25
# Physics steps at reset so objects placed at rest height settle into contact.
SETTLE_STEPS = 50
AGENT_POS_DIM = 9
POSE_DIM = 7
RELATIVE_DIM = 3  # an object's position minus the TCP's (tcp_relative_state)
ROOM_HALF_SIZE = 10.0  # m; bounds object positions in environment_state
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
MAX_CACHED_MODELS = 16


class PhysicsDivergedError(OptimusEnvError, RuntimeError):
    """The simulation produced non-finite values or MuJoCo reset it after an instability."""


def _image_shape(image_size: int | tuple[int, int]) -> tuple[int, int]:
    if isinstance(image_size, int | np.integer):
        shape = (int(image_size), int(image_size))
    else:
        shape = tuple(int(s) for s in image_size)
    if len(shape) != 2 or min(shape) < 8:
        raise InvalidInputError(
            f"image_size must be an int or (height, width) >= 8, got {image_size!r}."
        )
    return shape  # type: ignore[return-value]


def _widths(grasps) -> np.ndarray:
    return grasps.widths if grasps.widths is not None else np.zeros(len(grasps))


def _oracle_geometry(spec: ObjectSpec, with_shelf_grasps: bool) -> ObjectGeometry:
    if isinstance(spec, BoxObjectSpec):
        return BoxGeometry(spec.half_extents)
    assert isinstance(spec, MeshObjectSpec)
    library_object = spec.library_object
    validated = library_object.validated_grasps
    shelf = library_object.shelf_grasps.successful() if with_shelf_grasps else None
    return MeshGeometry(
        library_name=library_object.name,
        category=library_object.asset.category,
        vertices=library_object.asset.mesh.vertices,
        faces=library_object.asset.mesh.faces,
        convex_parts=library_object.decomposition.parts,
        grasps=validated.transforms,
        grasp_widths=_widths(validated),
        shelf_grasps=np.zeros((0, 4, 4)) if shelf is None else shelf.transforms,
        shelf_grasp_widths=np.zeros(0) if shelf is None else _widths(shelf),
    )


class OptimusEnv(gym.Env[dict[str, Any], np.ndarray]):
    """A Franka Panda on a table performing a :class:`~optimus_envs.tasks.base.Task`.

    Subclasses (``StackEnv`` and friends) fix the task and document it in Gymnasium's
    docstring sections; this class implements what they share. See
    :class:`optimus_envs.envs.stack.StackEnv` for the full API description.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(
        self,
        task: Task,
        obs_type: ObsType = "pixels_agent_pos",
        control_mode: ControlMode = "ee_delta_pose",
        camera_names: tuple[str, ...] | list[str] | None = None,
        image_size: int | tuple[int, int] = 84,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 640),
        render_camera: str = "overview",
        tcp_relative_state: bool = False,
        receptacle_split: str = "train",
    ) -> None:
        if obs_type not in OBS_TYPES:
            raise InvalidInputError(f"Unknown obs_type {obs_type!r}; choose one of {OBS_TYPES}.")
        if tcp_relative_state and "state" not in obs_type:
            raise InvalidInputError(
                f"tcp_relative_state extends environment_state, which obs_type={obs_type!r} "
                "has none; use obs_type='state' or 'pixels_agent_pos_state'."
            )
        if control_mode not in CONTROL_MODES:
            raise InvalidInputError(
                f"Unknown control_mode {control_mode!r}; choose one of {CONTROL_MODES}."
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidInputError(
                f"Unknown render_mode {render_mode!r}; choose None or one of "
                f"{self.metadata['render_modes']}."
            )
        cameras = tuple(task.default_cameras if camera_names is None else camera_names)
        for name in (*cameras, render_camera):
            if name not in CAMERAS:
                raise InvalidInputError(f"Unknown camera {name!r}; available: {tuple(CAMERAS)}.")
        if len(set(cameras)) != len(cameras):
            raise InvalidInputError(f"camera_names has duplicates: {cameras}.")
        self._check_split(task, receptacle_split)

        self.task = task
        self.obs_type = obs_type
        self.control_mode = control_mode
        self.camera_names = cameras
        self.image_size = _image_shape(image_size)
        self.render_mode = render_mode
        self.render_size = _image_shape(render_size)
        self.render_camera = render_camera
        self.tcp_relative_state = tcp_relative_state
        self.receptacle_split = receptacle_split

        self._models: dict[tuple[int, tuple[float, ...]], mujoco.MjModel] = {}
        # Object geometry is immutable: built once per object, not on every oracle() call
        # (the TAMP expert calls it every step, and a mesh geometry copies mesh and grasps).
        self._geometries: dict[ObjectSpec, ObjectGeometry] = {}
        # Locating the URDF searches the installed packages: 0.56 ms, once is enough.
        self._urdf_path = panda_urdf_path()
        self._camera_renderer: CameraRenderer | None = None
        self._video_renderer: CameraRenderer | None = None
        self._variant = -1
        self._parameters = np.full(len(task.scene_parameter_names), np.nan)
        self._model_token = 0
        self._load_variant(0, task.sample_scene_parameters(np.random.default_rng(0), "train"))
        self._goal = task.goal()
        self._arm_lower = self.model.jnt_range[self._arm_joint_ids, 0].copy()
        self._arm_upper = self.model.jnt_range[self._arm_joint_ids, 1].copy()
        self.velocity_limits = panda.arm_velocity_limits()
        control_dt = NUM_SUBSTEPS * PHYSICS_DT
        gains = panda.PandaGains()
        self._servo = JointTargetInterpolator(
            7, NUM_SUBSTEPS, control_dt, gains.arm_kv / gains.arm_kp
        )
        self._gripper = GripperRamp(PHYSICS_DT)
        if control_mode == "ee_delta_pose":
            ik_model = panda.build_panda_spec(ROBOT_BASE_POS, with_visuals=False).compile()
            self._controller: EEDeltaPoseController | JointDeltaPositionController = (
                EEDeltaPoseController(ik_model, panda.HOME_ARM_QPOS, control_dt)
            )
        else:
            self._controller = JointDeltaPositionController(
                self._arm_lower, self._arm_upper, self.velocity_limits, control_dt
            )
        self._mj_state_size = mujoco.mj_stateSize(self.model, STATE_SPEC)

        self.action_space = spaces.Box(-1.0, 1.0, (self._controller.action_dim,), np.float32)
        self.observation_space = self._make_observation_space()
        self._has_reset = False

    # --- construction -----------------------------------------------------------------
    @property
    def _arm_joint_ids(self) -> np.ndarray:
        return np.array([self.model.joint(n).id for n in panda.ARM_JOINT_NAMES])

    @property
    def _has_pixels(self) -> bool:
        return self.obs_type in ("pixels_agent_pos", "pixels_agent_pos_state")

    @property
    def _has_state(self) -> bool:
        return self.obs_type in ("state", "pixels_agent_pos_state")

    @staticmethod
    def _check_split(task: Task, split: str) -> None:
        if split not in task.scene_parameter_splits:
            raise InvalidInputError(
                f"Unknown receptacle_split {split!r}; choose one of {task.scene_parameter_splits}."
            )

    def _build_model(self, variant: int, parameters: np.ndarray) -> mujoco.MjModel:
        spec = panda.build_panda_spec(ROBOT_BASE_POS)
        panda.configure_physics(spec, PHYSICS_DT)
        add_environment(spec, self.render_size)
        add_fixed_box(spec, PEDESTAL)
        for box in (*self.task.surfaces_for(parameters), *self.task.obstacles_for(parameters)):
            add_fixed_box(spec, box)
        add_table_legs(spec, TABLE)
        for camera in CAMERAS.values():
            add_camera(spec, camera)
        for obj in self.task.objects_for(variant):
            add_object(spec, obj)
        return spec.compile()

    def _load_variant(self, variant: int, parameters: np.ndarray | None = None) -> None:
        """Switch to the model of ``variant``, compiled on first use and kept.

        At most ``MAX_CACHED_MODELS`` stay compiled, the oldest dropped first, so that
        PickPlace-19 and -72 reuse recent objects' models without holding one per object.
        """
        parameters = self._parameters if parameters is None else np.asarray(parameters, float)
        if variant == self._variant and np.array_equal(parameters, self._parameters):
            return
        key = (variant, tuple(float(p) for p in parameters))
        if key not in self._models:
            if len(self._models) >= MAX_CACHED_MODELS:
                del self._models[next(iter(self._models))]
            self._models[key] = self._build_model(variant, parameters)
        self.model = self._models[key]
        self._parameters = parameters.copy()
        self._surfaces = self.task.surfaces_for(parameters)
        self._model_token += 1
        self.data = mujoco.MjData(self.model)
        self.index = SceneIndex.from_model(
            self.model,
            tuple(o.name for o in self.task.objects_for(variant)),
            tuple(s.name for s in self._surfaces),
            tuple(s.support_group for s in self._surfaces),
        )
        # Renderers hold the model they were made for. They are made on first use, in
        # the process that renders: a GL context made before a fork (AsyncVectorEnv's
        # workers) would deadlock the children.
        for renderer in (self._camera_renderer, self._video_renderer):
            if renderer is not None:
                renderer.close()
        self._camera_renderer = self._video_renderer = None
        self._variant = variant

    def _make_observation_space(self) -> spaces.Dict:
        # Finite, physical bounds: the TCP stays within the arm's reach of its base (the
        # link lengths plus the TCP offset sum to 1.33 m: straight up the TCP reaches 2.1 m
        # above the floor), finger travel is 0-4 cm (a little slack for soft limits) and
        # objects stay in the room.
        base = np.asarray(ROBOT_BASE_POS, np.float32)
        reach = np.float32(1.4)
        agent_low = np.concatenate([base - reach, -np.ones(4), [-0.01, -0.01]]).astype(np.float32)
        agent_high = np.concatenate([base + reach, np.ones(4), [0.05, 0.05]]).astype(np.float32)
        agent_low[2] = 0.0
        entries: dict[str, spaces.Space] = {
            "agent_pos": spaces.Box(agent_low, agent_high, (AGENT_POS_DIM,), np.float32)
        }
        if self._has_pixels:
            entries["pixels"] = spaces.Dict(
                {
                    name: spaces.Box(0, 255, (*self.image_size, 3), np.uint8)
                    for name in self.camera_names
                }
            )
        if self._has_state:
            count = len(self.task.objects)
            low = np.tile(np.array([-ROOM_HALF_SIZE] * 3 + [-1.0] * 4), count)
            if self.tcp_relative_state:
                low = np.concatenate([low, np.full(RELATIVE_DIM * count, -2 * ROOM_HALF_SIZE)])
            parameters_low, parameters_high = self.task.scene_parameter_bounds()
            high = np.concatenate([-low, parameters_high])
            low = np.concatenate([low, parameters_low])
            entries["environment_state"] = spaces.Box(low, high, low.shape, np.float64)
        return spaces.Dict(entries)

    # --- Gymnasium API ----------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"sim_state", "receptacle_split"}
        if unknown:
            raise InvalidInputError(
                f"Unknown reset options {sorted(unknown)}; supported: ['receptacle_split', "
                "'sim_state']."
            )
        split = options.get("receptacle_split", self.receptacle_split)
        self._check_split(self.task, split)
        if options.get("sim_state") is not None:
            self.set_sim_state(options["sim_state"])
        else:
            self._reset_to_sampled_scene(split)
        self._has_reset = True
        return self._observation(), self._info()

    def _reset_to_sampled_scene(self, split: str) -> None:
        variant = self.task.sample_variant(self.np_random)
        parameters = self.task.sample_scene_parameters(self.np_random, split)
        self._load_variant(variant, parameters)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.index.arm_qpos] = panda.HOME_ARM_QPOS
        self.data.qpos[self.index.finger_qpos] = panda.FINGER_OPEN
        self.data.ctrl[self.index.arm_actuators] = panda.HOME_ARM_QPOS
        self.data.ctrl[self.index.gripper_actuator] = panda.FINGER_OPEN
        if len(parameters):
            placements = self.task.sample_placements(self.np_random, variant, parameters)
        else:
            placements = self.task.sample_placements(self.np_random, variant)
        for slot, name in enumerate(self.index.object_names):
            address = self.index.object_qpos[slot]
            self.data.qpos[address : address + 3] = placements[name].position
            self.data.qpos[address + 3 : address + 7] = placements[name].quaternion()
        self._servo.reset(panda.HOME_ARM_QPOS)
        for _ in range(SETTLE_STEPS):
            mujoco.mj_step(self.model, self.data)
        self._check_physics()
        mujoco.mj_fwdPosition(self.model, self.data)

    def step(self, action: np.ndarray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        self._require_reset("step()")
        action = self._validated_action(action)
        q_measured = self.data.qpos[self.index.arm_qpos].copy()
        targets = self._controller.arm_targets(q_measured, self._servo.target, action)
        self._servo.begin_step(targets)
        gripper_command = float(action[-1])
        for substep in range(1, NUM_SUBSTEPS + 1):
            self.data.ctrl[self.index.arm_actuators] = self._servo.ctrl(substep)
            self.data.ctrl[self.index.gripper_actuator] = self._gripper.next_ctrl(
                self.data.ctrl[self.index.gripper_actuator], gripper_command
            )
            mujoco.mj_step(self.model, self.data)
        self._check_physics()
        # mj_step leaves positions-derived quantities (poses, contacts) one substep stale.
        mujoco.mj_fwdPosition(self.model, self.data)
        info = self._info()
        success = info["is_success"]
        return self._observation(), 0.0 if success else -1.0, success, False, info

    def _require_reset(self, what: str) -> None:
        if not self._has_reset:
            raise gym.error.ResetNeeded(f"Call reset() before {what}.")

    def _validated_action(self, action: Any) -> np.ndarray:
        try:
            array = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise InvalidInputError(
                f"Action must be numeric, castable to float; got {type(action).__name__}: {error}"
            ) from None
        expected = self.action_space.shape
        if array.shape != expected:
            raise InvalidInputError(
                f"Action has shape {array.shape}, expected {expected} for control_mode="
                f"{self.control_mode!r}."
            )
        if not np.all(np.isfinite(array)):
            raise InvalidInputError(f"Action contains NaN or inf: {array}.")
        # Finite out-of-range values are clipped to the documented [-1, 1] box.
        return np.clip(array, -1.0, 1.0)

    def _check_physics(self) -> None:
        bad_qacc = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
        if bad_qacc or not np.all(np.isfinite(self.data.qpos)):
            raise PhysicsDivergedError(
                "MuJoCo became unstable (non-finite accelerations); the episode cannot "
                "continue. Reset the env. Please report the seed and actions."
            )

    def _observation(self) -> dict[str, Any]:
        obs: dict[str, Any] = {"agent_pos": self.agent_pos()}
        if self._has_pixels:
            if self._camera_renderer is None:
                self._camera_renderer = CameraRenderer(self.model, *self.image_size)
            obs["pixels"] = {
                name: self._camera_renderer.render(self.data, name) for name in self.camera_names
            }
        if self._has_state:
            obs["environment_state"] = self.environment_state()
        return obs

    def _info(self) -> dict[str, Any]:
        return {"is_success": self.is_success()}

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'.")
            return None
        if self._video_renderer is None:
            self._video_renderer = CameraRenderer(self.model, *self.render_size, pretty=True)
        return self._video_renderer.render(self.data, self.render_camera)

    def close(self) -> None:
        for renderer in (self._camera_renderer, self._video_renderer):
            if renderer is not None:
                renderer.close()
        self._camera_renderer = self._video_renderer = None

    # --- observations and success -----------------------------------------------------
    def agent_pos(self) -> np.ndarray:
        """TCP position (3), TCP quaternion wxyz (4), finger joint positions (2)."""
        tcp = self.index.tcp_body
        return np.concatenate(
            [self.data.xpos[tcp], self.data.xquat[tcp], self.data.qpos[self.index.finger_qpos]]
        ).astype(np.float32)

    def environment_state(self) -> np.ndarray:
        """Per object in ``task.objects`` order: position (3) and quaternion wxyz (4).

        With ``tcp_relative_state``, then per object in the same order its position minus
        the TCP's (3, world frame), as robosuite's object state carries ``gripper_to_cube``:
        a state-based policy then reads "over the target" from one input instead of from
        the difference of two metre-scale ones.
        """
        bodies = self.index.object_bodies
        parts = [np.concatenate([self.data.xpos[b], self.data.xquat[b]]) for b in bodies]
        if self.tcp_relative_state:
            tcp = self.data.xpos[self.index.tcp_body]
            parts += [self.data.xpos[b] - tcp for b in bodies]
        parts.append(self._parameters)
        return np.concatenate(parts).astype(np.float64)

    def is_success(self) -> bool:
        return goal_reached(self.model, self.data, self.index, self._goal)

    # --- exact save and restore -------------------------------------------------------
    @property
    def _has_variants(self) -> bool:
        return self.task.num_variants > 1

    @property
    def variant(self) -> int:
        """Which of the task's object assignments the current episode uses."""
        return self._variant

    @property
    def scene_parameters(self) -> np.ndarray:
        """The episode's scene parameters (``task.scene_parameter_names``), e.g. a shelf's
        sizes; empty for a fixed scene."""
        return self._parameters.copy()

    @property
    def sim_state_size(self) -> int:
        return (
            self._mj_state_size
            + self._servo.state_size
            + int(self._has_variants)
            + len(self.task.scene_parameter_names)
        )

    def get_sim_state(self) -> np.ndarray:
        """Flat float64 vector: MuJoCo's full integration state, then the servo's state,
        then (for tasks with several object variants) the variant index, then (for tasks
        with scene parameters) those parameters."""
        self._require_reset("get_sim_state()")
        mj_state = np.empty(self._mj_state_size)
        mujoco.mj_getState(self.model, self.data, mj_state, STATE_SPEC)
        variant = [float(self._variant)] if self._has_variants else []
        return np.concatenate([mj_state, self._servo.get_state(), variant, self._parameters])

    def set_sim_state(self, sim_state: np.ndarray) -> None:
        """Restore a vector from :meth:`get_sim_state` exactly (bitwise)."""
        state = np.asarray(sim_state, dtype=np.float64)
        if state.shape != (self.sim_state_size,):
            raise InvalidInputError(
                f"sim_state has shape {state.shape}, expected ({self.sim_state_size},) for "
                f"{self.task.name} (it must come from get_sim_state() of the same env id)."
            )
        if not np.all(np.isfinite(state)):
            raise InvalidInputError("sim_state contains NaN or inf; it is corrupt.")
        servo_end = self._mj_state_size + self._servo.state_size
        variant = self._variant
        if self._has_variants:
            stored = state[servo_end]
            if stored != round(stored) or not 0 <= stored < self.task.num_variants:
                raise InvalidInputError(
                    f"sim_state names object variant {stored}, but {self.task.name} has "
                    f"variants 0..{self.task.num_variants - 1}; the state is corrupt or from "
                    "another env id."
                )
            variant = int(stored)
        parameters = state[servo_end + int(self._has_variants) :]
        self.task.check_scene_parameters(parameters)
        if self._has_variants or len(parameters):
            self._load_variant(variant, parameters)
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_setState(self.model, self.data, state[: self._mj_state_size], STATE_SPEC)
        self._servo.set_state(state[self._mj_state_size : servo_end])
        mujoco.mj_fwdPosition(self.model, self.data)
        self._has_reset = True

    @property
    def controller(self) -> EEDeltaPoseController | JointDeltaPositionController:
        """The arm controller of ``control_mode`` (its scales convert actions to motion)."""
        return self._controller

    def action_scales(self) -> ActionScales:
        """What one unit of action moves in ``control_mode`` (for planners' experts)."""
        if isinstance(self._controller, EEDeltaPoseController):
            return ActionScales(
                self.control_mode,
                max_translation=self._controller.max_translation,
                max_rotation=self._controller.max_rotation,
            )
        return ActionScales(self.control_mode, max_joint_step=self._controller.max_step.copy())

    @property
    def model_token(self) -> int:
        """Changes whenever the env switches to another compiled MuJoCo model (a new
        object variant), so a planner knows its collision copy is stale."""
        return self._model_token

    def tcp_position(self) -> np.ndarray:
        """The TCP's world position now (float64 copy)."""
        return self.data.xpos[self.index.tcp_body].copy()

    # --- controller reference (for experts that replay planned trajectories) ------------
    def control_reference(self) -> np.ndarray:
        """What the next action's delta is applied to.

        ``ee_delta_pose``: the 4x4 TCP reference pose; ``joint_delta_position``: the seven
        reference joint positions. Deltas are anchored on this (the previous target, kept
        near the measured state), so an expert that computes its action from it makes the
        reference follow its trajectory exactly.
        """
        self._require_reset("control_reference()")
        q_measured = self.data.qpos[self.index.arm_qpos].copy()
        reference = self._servo.target
        if isinstance(self._controller, EEDeltaPoseController):
            return self._controller.reference_pose(q_measured, reference).as_matrix()
        return self._controller.reference_joints(q_measured, reference)

    # --- planner hooks ----------------------------------------------------------------
    def oracle(self) -> WorldState:
        """The privileged world state (robot, objects, surfaces, goal) for planners."""
        self._require_reset("oracle()")
        tcp, base = self.index.tcp_body, self.index.base_body
        robot = RobotState(
            joint_names=panda.ARM_JOINT_NAMES,
            q=self.data.qpos[self.index.arm_qpos],
            finger_q=self.data.qpos[self.index.finger_qpos],
            joint_lower=self._arm_lower,
            joint_upper=self._arm_upper,
            velocity_limits=self.velocity_limits,
            base_pose=Pose(self.data.xpos[base], self.data.xquat[base]),
            eef_pose=Pose(self.data.xpos[tcp], self.data.xquat[tcp]),
            eef_frame=panda.TCP_BODY,
            urdf_path=self._urdf_path,
        )
        objects = tuple(
            MovableObject(
                name=spec.name,
                pose=Pose(self.data.xpos[body], self.data.xquat[body]),
                geometry=self._oracle_geometry(spec),
                mass=spec.mass,
            )
            for spec, body in zip(
                self.task.objects_for(self._variant), self.index.object_bodies, strict=True
            )
        )
        surfaces = tuple(
            Surface(
                s.name,
                Pose(s.center, (1.0, 0.0, 0.0, 0.0)),
                s.half_extents,
                s.clearance_above,
                s.support_group,
            )
            for s in self._surfaces
        )
        held = held_objects(self.model, self.data, self.index)
        return WorldState(
            task=self.task.name,
            robot=robot,
            objects=objects,
            surfaces=surfaces,
            goal=self._goal,
            held_object=held[0] if held else None,
        )

    def _oracle_geometry(self, spec: ObjectSpec) -> ObjectGeometry:
        if spec not in self._geometries:
            self._geometries[spec] = _oracle_geometry(spec, self.task.uses_shelf_grasps)
        return self._geometries[spec]

    def collision_world(self) -> CollisionWorld:
        """A private model/data copy at the current configuration, for collision queries."""
        self._require_reset("collision_world()")
        return CollisionWorld(self.model, self.data.qpos.copy(), self.index)
