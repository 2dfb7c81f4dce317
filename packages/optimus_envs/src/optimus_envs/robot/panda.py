"""Build the Franka Panda into a :class:`mujoco.MjSpec` from the ``example-robot-data`` URDF.

Collision geometry is the URDF's own (STL meshes on the links, boxes on the fingers), so
Pinocchio and MuJoCo see the very same kinematics and shapes. Visuals are the decimated DAE
parts from :mod:`optimus_envs.assets.visual_meshes`.

The physics settings are the ones that make grasps hold (see ``STACK_NOTES.md``): MuJoCo's
default contacts let a grasped cube creep out of the fingers during fast arm motion, so the
finger geoms get direct stiffness/damping ``solref`` with contact priority, and the gripper
squeezes with about 70 N through a tendon-driven position actuator. Those contacts need the
discrete integrator and an elliptic friction cone, which :func:`configure_physics` sets.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.assets.panda_files import PandaFiles, find_panda_files
from optimus_envs.assets.visual_meshes import load_visual_parts
from optimus_envs.errors import InvalidInputError

ARM_JOINT_NAMES: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINT_NAMES: tuple[str, ...] = ("panda_finger_joint1", "panda_finger_joint2")
ARM_ACTUATOR_NAMES: tuple[str, ...] = tuple(f"actuator_joint{i}" for i in range(1, 8))
GRIPPER_ACTUATOR_NAME = "actuator_gripper"
GRIPPER_TENDON_NAME = "gripper_opening"
BASE_BODY = "panda_link0"
HAND_BODY = "panda_hand"
TCP_BODY = "panda_hand_tcp"
FINGER_BODIES: tuple[str, ...] = ("panda_leftfinger", "panda_rightfinger")
ROBOT_BODY_PREFIX = "panda_"

# Finger joint travel (metres per finger) as in the URDF.
FINGER_OPEN = 0.04
FINGER_CLOSED = 0.0
# The closed gripper's setpoint lies 2 cm beyond the fingers' closed stop, so the tendon
# servo always saturates at its force limit: a constant ~70 N squeeze on anything, as the
# real Franka hand's force-controlled grasp. With the setpoint at the stop, a thin wall (a
# mug's rim, 5 mm) would leave only a few mm of servo error and about 20 N.
GRIPPER_SQUEEZE_SETPOINT = -0.02

# Top-down over the middle of the table: TCP about 0.45 m in front of the base and 0.3 m
# above the table, fingers along the world y axis.
HOME_ARM_QPOS = np.array([0.0, -0.26, 0.0, -2.43, 0.0, 2.17, np.pi / 4])

VISUAL_GROUP = 2
COLLISION_GROUP = 3

# Mesh name in the DAE folder for each visual-carrying link.
_VISUAL_MESH_OF_BODY = {f"panda_link{i}": f"link{i}" for i in range(8)} | {
    HAND_BODY: "hand",
    "panda_leftfinger": "finger",
    "panda_rightfinger": "finger",
}


@dataclass(frozen=True)
class PandaGains:
    """Servo and contact settings of the arm and gripper.

    The arm servos are stiff position loops (the real robot's joint impedance controller
    is comparable); ``arm_armature`` adds the reflected rotor inertia that keeps them stable
    at a 2 ms timestep.
    """

    arm_kp: float = 4500.0
    arm_kv: float = 450.0
    arm_armature: float = 0.1
    gripper_kp: float = 7000.0
    gripper_kv: float = 50.0
    # Tendon force limit: split over two fingers this squeezes with about 70 N.
    gripper_force_limit: float = 140.0
    finger_solref: tuple[float, float] = (-1e6, -5000.0)
    # The closed stop and the fingers' mimic coupling must resist the full 140 N the
    # saturated squeeze applies to them: MuJoCo's default (0.02, 1) let the fingers sink
    # 12 mm past the stop and shear apart on a thin wall. 0.004 s is 2 timesteps, the
    # stiffest time constant MuJoCo allows here.
    finger_constraint_solref: tuple[float, float] = (0.004, 1.0)
    finger_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)


def _load_urdf_spec(files: PandaFiles) -> mujoco.MjSpec:
    urdf = files.urdf_text_with_absolute_paths()
    # Visuals are DAE, which MuJoCo cannot decode: discard them here and add our OBJ parts.
    # fusestatic=false keeps panda_hand and panda_hand_tcp as bodies.
    compiler = (
        '<mujoco><compiler discardvisual="true" fusestatic="false" strippath="false" '
        'balanceinertia="true"/></mujoco>'
    )
    urdf, count = re.subn(r"(<robot\b[^>]*>)", r"\1" + compiler, urdf, count=1)
    if count != 1:
        raise InvalidInputError(f"{files.urdf} does not look like a URDF (no <robot> element).")
    spec = mujoco.MjSpec.from_string(urdf)
    # Keep the contype=conaffinity=0 geoms added below; discardvisual would drop them.
    spec.compiler.discardvisual = False
    return spec


def _add_visuals(spec: mujoco.MjSpec, files: PandaFiles) -> None:
    parts_by_mesh = load_visual_parts(files.visual_mesh_dir)
    for body_name, mesh_name in _VISUAL_MESH_OF_BODY.items():
        body = spec.body(body_name)
        for index, part in enumerate(parts_by_mesh[mesh_name]):
            asset_name = f"visual_{mesh_name}_{index}"
            if spec.mesh(asset_name) is None:
                spec.add_mesh(name=asset_name, file=str(part.obj_path))
            geom = body.add_geom(
                name=f"{body_name}_visual_{index}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=asset_name,
                rgba=part.rgba,
                contype=0,
                conaffinity=0,
                group=VISUAL_GROUP,
                density=0.0,
            )
            if body_name == "panda_rightfinger":
                # The URDF turns the right finger's visual by pi about z.
                geom.quat = [0.0, 0.0, 0.0, 1.0]


def _configure_bodies_and_joints(spec: mujoco.MjSpec, gains: PandaGains) -> None:
    for body in spec.bodies:
        if body.name.startswith(ROBOT_BODY_PREFIX):
            body.gravcomp = 1.0
    for name in ARM_JOINT_NAMES:
        spec.joint(name).armature = gains.arm_armature
    for name in FINGER_JOINT_NAMES:
        # The URDF's 100 N effort limit would be fine, but the tendon sets the squeeze.
        spec.joint(name).actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        spec.joint(name).solref_limit = list(gains.finger_constraint_solref)
    for equality in spec.equalities:  # the URDF's finger mimic joint
        equality.solref = list(gains.finger_constraint_solref)
    finger_geom_count = 0
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            continue
        geom.group = COLLISION_GROUP
        if geom.parent.name in FINGER_BODIES:
            finger_geom_count += 1
            geom.name = f"{geom.parent.name}_collision_{finger_geom_count}"
            geom.solref = list(gains.finger_solref)
            geom.priority = 1
            geom.friction = list(gains.finger_friction)
        elif not geom.name:
            geom.name = f"{geom.parent.name}_collision"


def _exclude_srdf_pairs(spec: mujoco.MjSpec, files: PandaFiles) -> None:
    # The SRDF lists link pairs that touch by design (overlapping wrist meshes) or can never
    # touch; MuJoCo only skips parent-child pairs on its own.
    for pair in ET.parse(files.srdf).getroot().iter("disable_collisions"):
        spec.add_exclude(bodyname1=pair.get("link1"), bodyname2=pair.get("link2"))


def _add_actuators(spec: mujoco.MjSpec, gains: PandaGains) -> None:
    for joint_name, actuator_name in zip(ARM_JOINT_NAMES, ARM_ACTUATOR_NAMES, strict=True):
        joint = spec.joint(joint_name)
        actuator = spec.add_actuator(name=actuator_name, target=joint_name)
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_position(kp=gains.arm_kp, kv=gains.arm_kv)
        actuator.ctrlrange = list(joint.range)
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        # The URDF effort limits (87/12 Nm) already bound the joint torque.
        actuator.forcerange = list(joint.actfrcrange)
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE

    tendon = spec.add_tendon(name=GRIPPER_TENDON_NAME)
    for name in FINGER_JOINT_NAMES:
        tendon.wrap_joint(name, 0.5)
    gripper = spec.add_actuator(name=GRIPPER_ACTUATOR_NAME, target=GRIPPER_TENDON_NAME)
    gripper.trntype = mujoco.mjtTrn.mjTRN_TENDON
    gripper.set_to_position(kp=gains.gripper_kp, kv=gains.gripper_kv)
    gripper.ctrlrange = [GRIPPER_SQUEEZE_SETPOINT, FINGER_OPEN]
    gripper.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    gripper.forcerange = [-gains.gripper_force_limit, gains.gripper_force_limit]
    gripper.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE


def configure_physics(spec: mujoco.MjSpec, timestep: float = 0.002) -> None:
    """Solver options that the stiff finger contacts need (see the module docstring)."""
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0


def arm_velocity_limits(files: PandaFiles | None = None) -> np.ndarray:
    """The seven arm joints' velocity limits (rad/s) from the URDF's ``<limit>`` tags.

    MuJoCo's URDF importer drops them, so they are read from the file directly.
    """
    files = files or find_panda_files()
    joints = {j.get("name"): j for j in ET.parse(files.urdf).getroot().iter("joint")}
    return np.array([float(joints[n].find("limit").get("velocity")) for n in ARM_JOINT_NAMES])


def build_panda_spec(
    base_pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    gains: PandaGains | None = None,
    with_visuals: bool = True,
    files: PandaFiles | None = None,
) -> mujoco.MjSpec:
    """A spec holding the Panda with its base at ``base_pos``, ready to add a scene to.

    ``with_visuals=False`` skips the visual meshes (for kinematics-only models, such as the
    differential-IK model of the task-space controller).
    """
    files = files or find_panda_files()
    gains = gains or PandaGains()
    spec = _load_urdf_spec(files)
    spec.modelname = "optimus_panda"
    spec.compiler.degree = False
    spec.body(BASE_BODY).pos = list(base_pos)
    if with_visuals:
        _add_visuals(spec, files)
    _configure_bodies_and_joints(spec, gains)
    _exclude_srdf_pairs(spec, files)
    _add_actuators(spec, gains)
    configure_physics(spec)
    return spec
