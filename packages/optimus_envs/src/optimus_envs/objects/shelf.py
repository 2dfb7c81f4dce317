"""The shelf that shelf grasps are built for: the clearances a grasp must fit inside.

The Shelf tasks (the paper's Shelf: 1 m tall, three rungs 0.5 x 0.25 m) put objects on a
board with another board above it. A hand entering such a shelf cannot come from above,
so its grasps are built separately (:data:`~optimus_envs.objects.build.SHELF_GRASP_SETTINGS`)
against these numbers. A task's shelf must give at least this much: its rung spacing minus
the board thickness no less than :data:`SHELF_CLEARANCE`, its rungs no shallower than
:data:`SHELF_DEPTH` (a deeper rung needs a longer withdrawal than the validation's).
"""

from __future__ import annotations

SHELF_RUNG_SPACING = 0.3
"""m from the top of one rung to the top of the next."""
SHELF_BOARD_THICKNESS = 0.02
"""m, each rung board."""
SHELF_CLEARANCE = 0.28
"""m of free height between a rung's top and the underside of the rung above: the rung
spacing minus the board thickness."""
SHELF_DEPTH = 0.25
"""m from a rung's front edge to its back, along the robot's reach."""
SHELF_WIDTH = 0.5
"""m, a rung's width."""
