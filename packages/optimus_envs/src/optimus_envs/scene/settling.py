"""Does a library object come to rest on a table where it was put? The drop check.

A scene places objects a few millimetres above their support and lets them settle. An
object whose collision model (its convex decomposition) is wrong shows it there: it
explodes, sinks, slides away, topples or keeps jittering. :func:`settle_on_table` drops
one object 2 mm above the table, turned 0.6 rad about z, simulates it with the Panda
scene's physics for a second and measures each of those, and
:meth:`SettleResult.problems` names the ones past their limit.

The test suite checks the 19-object set (every category); ``benchmarks/object_settling.py``
checks all 72, whose first-run convex decompositions would cost the suite minutes.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from optimus_envs.objects.library import load_object
from optimus_envs.objects.mjspec import add_mesh_object
from optimus_envs.robot import panda
from optimus_envs.scene.builder import add_fixed_box
from optimus_envs.scene.layout import TABLE

DROP_HEIGHT = 0.002
SETTLE_SECONDS = 1.0


@dataclass(frozen=True)
class SettleLimits:
    """What still counts as resting where it was put."""

    speed: float = 0.01  # m/s at the end
    jitter: float = 5e-4  # m, largest range of the position over the last 100 steps
    sink: float = 0.003  # m below the table top
    slide: float = 0.02  # m from where it was dropped, in the table plane
    tilt_degrees: float = 5.0
    penetration: float = 2e-3  # m, deepest contact at the end


@dataclass(frozen=True)
class SettleResult:
    """One object's state after a second on the table."""

    name: str
    finite: bool  # False: the simulation blew up
    speed: float
    jitter: float
    height_above_table: float  # of the body origin; negative = below the top
    slide: float
    tilt_degrees: float
    penetration: float

    def problems(self, limits: SettleLimits | None = None) -> list[str]:
        """Each way the object failed to rest, in words; empty when it rests."""
        limits = limits or SettleLimits()
        if not self.finite:
            return [f"{self.name} exploded"]
        checks = [
            (self.speed >= limits.speed, f"is still moving at {self.speed:.3f} m/s"),
            (self.jitter >= limits.jitter, f"jitters by {self.jitter * 1000:.2f} mm"),
            (self.height_above_table <= -limits.sink, "sank into the table"),
            (self.slide >= limits.slide, f"slid or bounced {self.slide * 1000:.0f} mm"),
            (self.tilt_degrees >= limits.tilt_degrees, f"toppled ({self.tilt_degrees:.1f} deg)"),
            (
                self.penetration >= limits.penetration,
                f"penetrates the table by {self.penetration * 1000:.1f} mm",
            ),
        ]
        return [f"{self.name} {message}" for failed, message in checks if failed]


def _dropped_on_table(name: str) -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    obj = load_object(name)
    spec = mujoco.MjSpec()
    panda.configure_physics(spec)
    add_fixed_box(spec, TABLE)
    add_mesh_object(spec, "object", obj.asset, obj.decomposition, obj.asset.material.rgba)
    model = spec.compile()
    data = mujoco.MjData(model)
    body = model.body("object").id
    address = model.jnt_qposadr[model.body_jntadr[body]]
    data.qpos[address : address + 3] = [0.6, 0.0, TABLE.top_z + DROP_HEIGHT]
    data.qpos[address + 3 : address + 7] = [np.cos(0.3), 0.0, 0.0, np.sin(0.3)]
    return model, data, body


def settle_on_table(name: str, seconds: float = SETTLE_SECONDS) -> SettleResult:
    """Drop library object ``name`` on a table and measure how it comes to rest."""
    model, data, body = _dropped_on_table(name)
    steps = round(seconds / model.opt.timestep)
    start = data.qpos[:3].copy()
    late_positions = []
    for step in range(steps):
        mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)):
            nan = float("nan")
            return SettleResult(name, False, nan, nan, nan, nan, nan, nan)
        if step >= steps - 100:
            late_positions.append(data.xpos[body].copy())
    upright = float(np.clip(data.xmat[body].reshape(3, 3)[2, 2], -1.0, 1.0))
    return SettleResult(
        name=name,
        finite=True,
        speed=float(np.linalg.norm(data.qvel[:3])),
        jitter=float(np.ptp(np.array(late_positions), axis=0).max()),
        height_above_table=float(data.xpos[body][2] - TABLE.top_z),
        slide=float(np.linalg.norm(data.xpos[body][:2] - start[:2])),
        tilt_degrees=float(np.degrees(np.arccos(upright))),
        penetration=float(-np.min(data.contact.dist[: data.ncon], initial=0.0)),
    )
