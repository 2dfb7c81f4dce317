"""The fixed layout shared by all tasks: robot mount, table and cameras.

The world origin is on the floor under the robot. The robot stands on a pedestal whose
top is level with the table, and the table's working area starts 0.2 m in front of the
base, so the paper's 28 x 28 cm Stack area (centred 0.5 m ahead) sits in the Panda's
comfortable, dexterous range.
"""

from __future__ import annotations

from optimus_envs.scene.elements import CameraSpec, FixedBoxSpec

TABLE_TOP_Z = 0.8
ROBOT_BASE_POS = (0.0, 0.0, TABLE_TOP_Z)
WORKSPACE_CENTER = (0.5, 0.0, TABLE_TOP_Z)

TABLE_THICKNESS = 0.05
TABLE = FixedBoxSpec(
    name="table",
    center=(0.65, 0.0, TABLE_TOP_Z - TABLE_THICKNESS / 2),
    half_extents=(0.45, 0.7, TABLE_THICKNESS / 2),
    rgba=(0.78, 0.69, 0.58, 1.0),
)
PEDESTAL = FixedBoxSpec(
    name="pedestal",
    center=(-0.02, 0.0, TABLE_TOP_Z / 2),
    half_extents=(0.14, 0.14, TABLE_TOP_Z / 2),
    rgba=(0.25, 0.25, 0.28, 1.0),
)

_LOOK_AT = (0.5, 0.0, TABLE_TOP_Z + 0.05)

CAMERAS: dict[str, CameraSpec] = {
    camera.name: camera
    for camera in (
        # The paper's single forward-facing view, angled down over the workspace.
        CameraSpec("front", pos=(1.1, 0.0, 1.3), target=(0.45, 0.0, 0.86), fovy=45.0),
        # The PickPlace family's view: the same direction, wide enough for both platforms
        # and all bins (y from -0.5 to 0.5 m), as the paper picks a view per task.
        CameraSpec("front_wide", pos=(1.25, 0.0, 1.5), target=(0.45, 0.0, 0.8), fovy=58.0),
        CameraSpec("left_shoulder", pos=(0.35, 0.75, 1.45), target=_LOOK_AT, fovy=50.0),
        CameraSpec("right_shoulder", pos=(0.35, -0.75, 1.45), target=_LOOK_AT, fovy=50.0),
        # The Shelf family's shoulder views: in front of the shelf's open face, to either
        # side of the arm, looking in at both the bottom and the middle rung.
        CameraSpec("shelf_left", pos=(0.1, 0.66, 1.3), target=(0.62, -0.02, 1.02), fovy=55.0),
        CameraSpec("shelf_right", pos=(0.1, -0.66, 1.3), target=(0.62, 0.02, 1.02), fovy=55.0),
        # Behind the fingers, looking along the approach axis (hand +z).
        CameraSpec(
            "wrist",
            pos=(0.06, 0.0, 0.02),
            target=(0.0, 0.0, 0.15),
            fovy=75.0,
            body="panda_hand",
        ),
        # Wide three-quarter view for videos (render_mode="rgb_array").
        CameraSpec("overview", pos=(1.7, -1.05, 1.85), target=(0.4, 0.0, 0.95), fovy=45.0),
    )
}
