"""Grasp sets in the ACRONYM dataset's HDF5 layout, in our TCP convention.

ACRONYM (Eppner, Mousavian and Fox, 2020) stores, per object, simulated Franka grasps as an
HDF5 file. The layout read by ``acronym_tools.load_grasps``/``load_mesh`` (NVlabs/acronym,
``acronym_tools/acronym.py``) and written here:

====================================================  ========  =================================
key                                                   shape     meaning
====================================================  ========  =================================
``grasps/transforms``                                 (N,4,4)   hand (gripper base) pose in the
                                                                scaled mesh frame, float64
``grasps/qualities/flex/object_in_gripper``           (N,)      1 held after shaking, 0 dropped
``grasps/qualities/flex/<other>``                     (N,)      optional further FleX metrics
``object/file``                                       ()        mesh path relative to the mesh
                                                                root, e.g. ``meshes/Mug/<id>.obj``
``object/scale``                                      ()        factor applied to the mesh file
``object/mass``, ``object/friction``                  ()        kg, Coulomb coefficient
``object/density``                                    ()        kg/m^3, where present
``gripper/type``                                      ()        ``"panda"``
====================================================  ========  =================================

Optimus extensions, which ACRONYM's own tools ignore and which are optional when reading (real
ACRONYM files and Optimus files written before them lack them):

====================================================  ========  =================================
``grasps/widths``                                     (N,)      finger opening at contact, m
``grasps/approaches``                                 (N,3)     unit approach direction in the
                                                                mesh frame (the hand's and the
                                                                TCP's +z column), float64
attribute ``approach_mode`` of the file (root)        str       how the grasps were sampled:
                                                                ``"any"`` (any direction, as
                                                                table-top sets) or
                                                                ``"horizontal"`` (shelf sets)
====================================================  ========  =================================

Strings are written as HDF5 variable-length UTF-8 strings (h5py's default for ``str``); h5py 3
reads them back as ``bytes``, which is why ACRONYM readers call ``.decode()`` on ``object/file``.
Without ``grasps/approaches`` the approaches come from the transforms; with it, they must agree
with them (a file whose approaches contradict its poses is corrupt). Without ``approach_mode``
a file reads as ``"any"``.

In memory a :class:`GraspSet` holds *TCP* poses (MuJoCo body ``panda_hand_tcp``: +z is the
approach direction, the fingers close along +-y); the conversion to and from ACRONYM's hand frame
happens only at the file boundary, in :func:`tcp_from_acronym` and :func:`acronym_from_tcp`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from optimus_envs.errors import InvalidInputError

# Hand base to the centre of the finger pads along the hand's +z, in metres. Two independent
# sources agree: NVlabs/contact_graspnet (same authors, trained on ACRONYM), file
# gripper_control_points/panda_gripper_coords.yml, puts the finger-pad centres at
# (+-0.0399, 0, 0.1034) and the fingertips at z = 0.112204 in ACRONYM's grasp frame (ACRONYM's
# own marker in acronym_tools.create_gripper_marker ends its finger cylinders at z = 0.11217);
# and the Panda URDF of example-robot-data (robots/panda_description/urdf/panda.urdf) places
# panda_hand_tcp at xyz="0 0 0.1034" from panda_hand with rpy="0 0 0". So ACRONYM's grasp frame
# origin is the panda_hand origin and our TCP is the pad centre, not the fingertip end.
ACRONYM_TCP_OFFSET = 0.1034

# The quarter turn about the approach axis between the two frames: ACRONYM's fingers sit at
# x = +-0.041 (create_gripper_marker; contact_graspnet's PandaGripper translates its fingers
# along x), ours close along y (panda_finger_joint1 axis="0 1 0" in the URDF). This rotation maps
# our +y onto ACRONYM's -x and our +x onto ACRONYM's +y; the half-turn variant would be the same
# physical grasp because the Panda hand is symmetric under a half turn about its approach axis.
_ACRONYM_R_TCP = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])

_HAND_T_TCP = np.eye(4)
_HAND_T_TCP[:3, :3] = _ACRONYM_R_TCP
_HAND_T_TCP[2, 3] = ACRONYM_TCP_OFFSET
# Written out rather than inverted numerically so that both directions are exact.
_TCP_T_HAND = np.eye(4)
_TCP_T_HAND[:3, :3] = _ACRONYM_R_TCP.T
_TCP_T_HAND[2, 3] = -ACRONYM_TCP_OFFSET

TRANSFORMS_KEY = "grasps/transforms"
QUALITY_GROUP = "grasps/qualities/flex"
SUCCESS_KEY = f"{QUALITY_GROUP}/object_in_gripper"
WIDTHS_KEY = "grasps/widths"  # Optimus extension, not in ACRONYM
APPROACHES_KEY = "grasps/approaches"  # Optimus extension, not in ACRONYM
APPROACH_MODE_ATTR = "approach_mode"  # Optimus extension: a root attribute
APPROACH_ANY = "any"
APPROACH_HORIZONTAL = "horizontal"
APPROACH_MODES: tuple[str, ...] = (APPROACH_ANY, APPROACH_HORIZONTAL)
GRIPPER_TYPE = "panda"

# Keys every grasp file must have for us to use it (and that write_acronym_h5 always writes).
ACRONYM_REQUIRED_KEYS: tuple[str, ...] = (
    TRANSFORMS_KEY,
    SUCCESS_KEY,
    "object/file",
    "object/scale",
    "object/mass",
    "object/friction",
    "gripper/type",
)

# How far a stored approach may be from its transform's +z column (float32 round trips).
_APPROACH_ATOL = 1e-5
# Orthonormality tolerance when validating stored rotations: loose enough for transforms that
# went through float32 somewhere, tight enough to catch a transposed or garbage matrix.
_ROTATION_ATOL = 1e-4


def tcp_from_acronym(hand_poses: np.ndarray) -> np.ndarray:
    """ACRONYM hand poses, shape (4, 4) or (N, 4, 4), to our TCP poses in the same frame.

    Verified: for ACRONYM's marker fingers at (+-0.041, 0, z) the returned TCP has them on its
    +-y axis, and the TCP origin is :data:`ACRONYM_TCP_OFFSET` along the hand's +z, i.e. the
    approach direction, which stays the TCP's +z.
    """
    return np.asarray(hand_poses, np.float64) @ _HAND_T_TCP


def acronym_from_tcp(tcp_poses: np.ndarray) -> np.ndarray:
    """Inverse of :func:`tcp_from_acronym`: our TCP poses to ACRONYM hand poses."""
    return np.asarray(tcp_poses, np.float64) @ _TCP_T_HAND


@dataclass(frozen=True, eq=False)
class GraspSet:
    """Grasps of one object: TCP poses in the object frame and their simulated outcome.

    ``success`` is ACRONYM's ``object_in_gripper`` quality (1.0 held through the shake, 0.0
    failed); ``widths``, when known, is the finger opening at contact in metres.
    ``approach_mode`` says how the grasps were sampled: ``"any"`` (table-top sets, and every
    ACRONYM file) or ``"horizontal"`` (shelf sets, see
    :class:`~optimus_envs.objects.grasp_sampling.HorizontalApproach`).
    """

    transforms: np.ndarray
    success: np.ndarray
    widths: np.ndarray | None = None
    approach_mode: str = APPROACH_ANY

    def __post_init__(self) -> None:
        transforms = np.asarray(self.transforms, np.float64)
        if transforms.ndim != 3 or transforms.shape[1:] != (4, 4):
            raise InvalidInputError(
                f"GraspSet transforms must be (N, 4, 4), got {transforms.shape}."
            )
        count = transforms.shape[0]
        success = np.asarray(self.success, np.float64)
        if success.shape != (count,):
            raise InvalidInputError(f"GraspSet success must be ({count},), got {success.shape}.")
        object.__setattr__(self, "transforms", transforms)
        object.__setattr__(self, "success", success)
        if self.widths is not None:
            widths = np.asarray(self.widths, np.float64)
            if widths.shape != (count,):
                raise InvalidInputError(f"GraspSet widths must be ({count},), got {widths.shape}.")
            object.__setattr__(self, "widths", widths)
        if self.approach_mode not in APPROACH_MODES:
            raise InvalidInputError(
                f"GraspSet approach_mode must be one of {APPROACH_MODES}, "
                f"got {self.approach_mode!r}."
            )

    @property
    def approaches(self) -> np.ndarray:
        """(N, 3) unit approach directions in the set's frame: the TCP's +z column."""
        return self.transforms[:, :3, 2].copy()

    def __len__(self) -> int:
        return int(self.transforms.shape[0])

    def successful(self) -> GraspSet:
        """Only the grasps that held the object in simulation."""
        keep = self.success >= 0.5
        widths = None if self.widths is None else self.widths[keep]
        return GraspSet(self.transforms[keep], self.success[keep], widths, self.approach_mode)

    def transformed(self, frame_T_object: np.ndarray) -> GraspSet:
        """The same grasps expressed in another frame, given that frame's pose of the object."""
        return GraspSet(
            np.asarray(frame_T_object) @ self.transforms,
            self.success,
            self.widths,
            self.approach_mode,
        )


@dataclass(frozen=True)
class AcronymObjectInfo:
    """The ``object/*`` entries of an ACRONYM grasp file."""

    mesh_file: str  # relative to the mesh root, e.g. "meshes/Mug/<id>.obj"
    scale: float
    mass: float  # kg
    friction: float
    density: float | None  # kg/m^3, None where the file has none


def write_acronym_h5(
    path: str | Path,
    grasps: GraspSet,
    mesh_file: str,
    scale: float,
    mass: float,
    friction: float,
    density: float | None = None,
    extra_qualities: dict[str, np.ndarray] | None = None,
) -> None:
    """Write ``grasps`` (TCP poses in the scaled mesh frame) as an ACRONYM grasp file.

    ``extra_qualities`` adds per-grasp metrics next to ``object_in_gripper`` (ACRONYM's are
    ``object_motion_during_{closing,shaking}_{linear,angular}``). The approaches and the set's
    approach mode are written too (see the module docstring).
    """
    count = len(grasps)
    qualities = dict(extra_qualities or {})
    for name, values in qualities.items():
        if not name or "/" in name or name == "object_in_gripper":
            raise InvalidInputError(f"Invalid extra quality name {name!r}.")
        if np.shape(values) != (count,):
            raise InvalidInputError(f"Quality {name!r} must be ({count},), got {np.shape(values)}.")
    with h5py.File(path, "w") as f:
        f.create_dataset(TRANSFORMS_KEY, data=acronym_from_tcp(grasps.transforms))
        f.create_dataset(SUCCESS_KEY, data=grasps.success.astype(np.float64))
        for name, values in qualities.items():
            f.create_dataset(f"{QUALITY_GROUP}/{name}", data=np.asarray(values, np.float64))
        if grasps.widths is not None:
            f.create_dataset(WIDTHS_KEY, data=grasps.widths)
        f.create_dataset(APPROACHES_KEY, data=grasps.approaches)
        f.attrs[APPROACH_MODE_ATTR] = grasps.approach_mode
        f.create_dataset("object/file", data=mesh_file, dtype=h5py.string_dtype())
        f.create_dataset("object/scale", data=np.float64(scale))
        f.create_dataset("object/mass", data=np.float64(mass))
        f.create_dataset("object/friction", data=np.float64(friction))
        if density is not None:
            f.create_dataset("object/density", data=np.float64(density))
        f.create_dataset("gripper/type", data=GRIPPER_TYPE, dtype=h5py.string_dtype())


def read_acronym_h5(path: str | Path) -> tuple[GraspSet, AcronymObjectInfo]:
    """Read and validate an ACRONYM grasp file; grasps come back as TCP poses.

    Raises ``ValueError`` naming the file and the offending key when the file does not have
    ACRONYM's layout, rather than handing wrong grasps to the planner.
    """
    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except OSError as error:
        raise InvalidInputError(
            f"{path} is not a readable HDF5 file ({error}); re-download it."
        ) from error
    with f:
        for key in ACRONYM_REQUIRED_KEYS:
            if key not in f or not isinstance(f[key], h5py.Dataset):
                raise InvalidInputError(_schema_error(path, key, "is missing"))
        hand_poses = _read_array(f, path, TRANSFORMS_KEY)
        if hand_poses.ndim != 3 or hand_poses.shape[1:] != (4, 4):
            raise InvalidInputError(
                _schema_error(path, TRANSFORMS_KEY, f"has shape {hand_poses.shape}")
            )
        _check_rigid(path, hand_poses)
        count = hand_poses.shape[0]
        success = _read_array(f, path, SUCCESS_KEY)
        if success.shape != (count,):
            raise InvalidInputError(_schema_error(path, SUCCESS_KEY, f"has shape {success.shape}"))
        if np.any((success < 0) | (success > 1)):
            raise InvalidInputError(_schema_error(path, SUCCESS_KEY, "has values outside [0, 1]"))
        widths = None
        if WIDTHS_KEY in f:
            widths = _read_array(f, path, WIDTHS_KEY)
            if widths.shape != (count,):
                raise InvalidInputError(
                    _schema_error(path, WIDTHS_KEY, f"has shape {widths.shape}")
                )
        if APPROACHES_KEY in f:
            approaches = _read_array(f, path, APPROACHES_KEY)
            if approaches.shape != (count, 3):
                raise InvalidInputError(
                    _schema_error(path, APPROACHES_KEY, f"has shape {approaches.shape}")
                )
            if not np.allclose(approaches, hand_poses[:, :3, 2], atol=_APPROACH_ATOL):
                raise InvalidInputError(
                    _schema_error(path, APPROACHES_KEY, "disagrees with the transforms' +z")
                )
        approach_mode = f.attrs.get(APPROACH_MODE_ATTR, APPROACH_ANY)
        if isinstance(approach_mode, bytes | np.bytes_):
            approach_mode = approach_mode.decode("utf-8")
        if approach_mode not in APPROACH_MODES:
            raise InvalidInputError(
                f"{path}: attribute {APPROACH_MODE_ATTR!r} is {approach_mode!r}, not one of "
                f"{APPROACH_MODES}; regenerate the file."
            )
        gripper = _read_string(f, path, "gripper/type")
        if gripper.lower() not in ("panda", "franka"):
            raise InvalidInputError(
                f"{path}: gripper/type is {gripper!r}; only Franka Panda grasps can be "
                "converted to our TCP frame."
            )
        info = AcronymObjectInfo(
            mesh_file=_read_string(f, path, "object/file"),
            scale=_read_positive(f, path, "object/scale"),
            mass=_read_positive(f, path, "object/mass"),
            friction=_read_positive(f, path, "object/friction"),
            density=_read_positive(f, path, "object/density") if "object/density" in f else None,
        )
    return GraspSet(tcp_from_acronym(hand_poses), success, widths, str(approach_mode)), info


def _schema_error(path: Path, key: str, problem: str) -> str:
    return (
        f"{path}: ACRONYM key {key!r} {problem}. The file is corrupt or not an ACRONYM grasp "
        f"file (expected keys: {', '.join(ACRONYM_REQUIRED_KEYS)}); re-download or regenerate it."
    )


def _read_array(f: h5py.File, path: Path, key: str) -> np.ndarray:
    dataset = f[key]
    if not isinstance(dataset, h5py.Dataset) or dataset.dtype.kind not in "biuf":
        raise InvalidInputError(_schema_error(path, key, "is not numeric"))
    values = np.asarray(dataset[()], np.float64)
    if not np.all(np.isfinite(values)):
        raise InvalidInputError(_schema_error(path, key, "has non-finite values"))
    return values


def _read_positive(f: h5py.File, path: Path, key: str) -> float:
    values = _read_array(f, path, key)
    if values.size != 1 or values.ndim > 1:
        raise InvalidInputError(_schema_error(path, key, f"has shape {values.shape}, not a scalar"))
    value = float(values.reshape(()))
    if value <= 0:
        raise InvalidInputError(_schema_error(path, key, f"is {value}, not positive"))
    return value


def _read_string(f: h5py.File, path: Path, key: str) -> str:
    dataset = f[key]
    if dataset.shape not in ((), (1,)) or dataset.dtype.kind not in "OSU":
        raise InvalidInputError(_schema_error(path, key, "is not a string"))
    value = dataset[()]
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0]
    if isinstance(value, bytes | np.bytes_):
        value = value.decode("utf-8")
    if not isinstance(value, str) or not value:
        raise InvalidInputError(_schema_error(path, key, "is not a non-empty string"))
    return value


def _check_rigid(path: Path, poses: np.ndarray) -> None:
    rotations = poses[:, :3, :3]
    gram = np.einsum("nji,njk->nik", rotations, rotations)
    orthonormal = np.allclose(gram, np.eye(3), atol=_ROTATION_ATOL)
    proper = np.all(np.linalg.det(rotations) > 0)
    bottom = np.allclose(poses[:, 3, :], [0.0, 0.0, 0.0, 1.0], atol=_ROTATION_ATOL)
    if not (orthonormal and proper and bottom):
        raise InvalidInputError(_schema_error(path, TRANSFORMS_KEY, "holds non-rigid transforms"))
