"""A library object ready for simulation: mesh, convex parts and (lazily) grasps.

Plain data, apart from the pipeline that builds it (:mod:`optimus_envs.objects.build`), so
that scene descriptions can refer to it without importing the build machinery.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from optimus_envs.errors import InvalidInputError
from optimus_envs.objects.acronym import GraspSet
from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.decomposition import ConvexDecomposition


@dataclass(frozen=True, eq=False)
class LibraryObject:
    """An object ready for simulation; its grasp set is built or loaded when first asked for.

    Simulating needs only the mesh and its convex parts; the grasps (seconds of validation
    per object) are needed by planners, through the env's oracle. ``grasp_loader`` returns
    them (the library's cached :func:`~optimus_envs.objects.library.load_grasps`);
    ``shelf_grasp_loader`` returns the shelf set (horizontal approaches validated under a
    board, :func:`~optimus_envs.objects.library.load_shelf_grasps`), None where the object
    was made without one.
    """

    asset: ObjectAsset
    decomposition: ConvexDecomposition
    grasp_loader: Callable[[], GraspSet] = field(repr=False)
    shelf_grasp_loader: Callable[[], GraspSet] | None = field(default=None, repr=False)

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

    @property
    def shelf_grasps(self) -> GraspSet:
        """Every tested shelf candidate, with ``success`` 1 (held) or 0; possibly none held."""
        if self.shelf_grasp_loader is None:
            raise InvalidInputError(
                f"{self.name} was made without a shelf grasp loader; load it with "
                "optimus_envs.objects.library.load_object to get its shelf grasps."
            )
        return self.shelf_grasp_loader()

    @property
    def validated_shelf_grasps(self) -> GraspSet:
        """The shelf grasps that held; empty for an object the hand cannot take off a shelf."""
        return self.shelf_grasps.successful()
