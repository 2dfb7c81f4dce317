"""A library object ready for simulation: mesh, convex parts and (lazily) grasps.

Plain data, apart from the pipeline that builds it (:mod:`optimus_envs.objects.build`), so
that scene descriptions can refer to it without importing the build machinery.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from optimus_envs.objects.acronym import GraspSet
from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.decomposition import ConvexDecomposition


@dataclass(frozen=True, eq=False)
class LibraryObject:
    """An object ready for simulation; its grasp set is built or loaded when first asked for.

    Simulating needs only the mesh and its convex parts; the grasps (seconds of validation
    per object) are needed by planners, through the env's oracle. ``grasp_loader`` returns
    them (the library's cached :func:`~optimus_envs.objects.library.load_grasps`).
    """

    asset: ObjectAsset
    decomposition: ConvexDecomposition
    grasp_loader: Callable[[], GraspSet] = field(repr=False)

    @property
    def name(self) -> str:
        return self.asset.name

    @property
    def grasps(self) -> GraspSet:
        """Every tested candidate, with ``success`` 1 (held) or 0."""
        return self.grasp_loader()

    @property
    def validated_grasps(self) -> GraspSet:
        return self.grasps.successful()
