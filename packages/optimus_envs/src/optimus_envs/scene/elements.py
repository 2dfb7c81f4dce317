"""Plain descriptions of what a task puts in the scene, independent of MuJoCo."""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class BoxObjectSpec:
    """A movable box on a free joint (the Stack family's blocks)."""

    name: str
    half_extents: Vec3
    rgba: RGBA
    mass: float
    friction: Vec3 = (1.0, 0.005, 0.0001)

    def __post_init__(self) -> None:
        if min(self.half_extents) <= 0 or self.mass <= 0:
            raise ValueError(f"{self.name}: half-extents and mass must be positive.")


@dataclass(frozen=True)
class FixedBoxSpec:
    """A static box whose top face is a support surface (table, platform)."""

    name: str
    center: Vec3
    half_extents: Vec3
    rgba: RGBA

    @property
    def top_z(self) -> float:
        return self.center[2] + self.half_extents[2]


@dataclass(frozen=True)
class CameraSpec:
    """A camera looking from ``pos`` at ``target``; on ``body`` if set, else fixed in the world.

    For body cameras ``pos`` and ``target`` are in the body frame.
    """

    name: str
    pos: Vec3
    target: Vec3
    fovy: float = 45.0
    body: str | None = None
