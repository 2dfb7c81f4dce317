"""The object library: every object by name, with its collision model and grasp set.

An object is usable in a scene once it has (1) a convex decomposition and (2) a grasp file
in ACRONYM's layout whose grasps were validated in MuJoCo with the env's gripper. Both are
built on first use by :mod:`optimus_envs.objects.build` and cached. Shelf tasks also need
(3) a shelf grasp set (:func:`load_shelf_grasps`), built and cached the same way on first use.

Objects come from the procedural catalog (the embedded default) or, when
``OPTIMUS_SHAPENET_DIR`` and ``OPTIMUS_ACRONYM_DIR`` are set, from real ShapeNet meshes with
their ACRONYM grasps (which are then re-validated with our gripper, as the paper found that
not all ACRONYM grasps hold under a different simulator and controller).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache, partial

from optimus_envs.errors import AssetBuildError, UnknownNameError
from optimus_envs.objects.acronym import GraspSet
from optimus_envs.objects.asset import ObjectAsset
from optimus_envs.objects.build import SHELF_GRASP_SETTINGS, build_grasps
from optimus_envs.objects.catalog import OBJECT_SETS, build_catalog
from optimus_envs.objects.decomposition import decompose
from optimus_envs.objects.library_object import LibraryObject
from optimus_envs.objects.shapenet import load_shapenet_assets, shapenet_dirs


@dataclass(frozen=True)
class LibrarySource:
    """Where the library's objects come from, and their dataset grasps if imported."""

    assets: dict[str, ObjectAsset]
    dataset_grasps: dict[str, GraspSet]
    description: str


@lru_cache(maxsize=1)
def library_source() -> LibrarySource:
    """ShapeNet + ACRONYM when both directories are configured, else the procedural catalog."""
    dirs = shapenet_dirs()
    if dirs is None:
        assets = {asset.name: asset for asset in build_catalog()}
        return LibrarySource(assets, {}, "procedural catalog")
    imported = load_shapenet_assets(*dirs)
    return LibrarySource(
        {asset.name: asset for asset, _ in imported},
        {asset.name: grasps for asset, grasps in imported},
        f"ShapeNet {dirs[0]} with ACRONYM {dirs[1]}",
    )


def library_assets() -> dict[str, ObjectAsset]:
    return library_source().assets


def object_set(name: str) -> tuple[str, ...]:
    """The object names of a named set (``"1"``, ``"19"`` or ``"72"``)."""
    if shapenet_dirs() is not None:
        names = sorted(library_assets())
        sizes = {key: len(value) for key, value in OBJECT_SETS.items()}
        if name not in sizes:
            raise UnknownNameError(f"Unknown object set {name!r}; have {sorted(sizes)}.")
        return tuple(names[: sizes[name]])
    if name not in OBJECT_SETS:
        raise UnknownNameError(f"Unknown object set {name!r}; have {sorted(OBJECT_SETS)}.")
    return OBJECT_SETS[name]


def _asset(name: str) -> ObjectAsset:
    assets = library_assets()
    if name not in assets:
        raise UnknownNameError(
            f"No library object {name!r}. Valid names: {', '.join(sorted(assets))}."
        )
    return assets[name]


@cache
def load_object(name: str) -> LibraryObject:
    """One library object by name; its decomposition is built on first use and cached."""
    asset = _asset(name)
    return LibraryObject(
        asset,
        decompose(asset.mesh),
        partial(load_grasps, name),
        partial(load_shelf_grasps, name),
    )


@cache
def load_grasps(name: str) -> GraspSet:
    """The grasp set of a library object, built on first use (seconds) and cached on disk."""
    obj = load_object(name)
    grasps, path, _cached = build_grasps(
        obj.asset, obj.decomposition, source_grasps=library_source().dataset_grasps.get(name)
    )
    if len(grasps.successful()) == 0:
        raise AssetBuildError(
            f"{name} has no grasp that holds in simulation ({len(grasps)} tried, {path}); "
            "it cannot be used in a pick-and-place task."
        )
    return grasps


@cache
def load_shelf_grasps(name: str) -> GraspSet:
    """The shelf grasp set of a library object, built on first use and cached on disk.

    Horizontal approaches validated under the board above (:data:`SHELF_GRASP_SETTINGS`),
    every tested candidate with its outcome, like :func:`load_grasps`. Unlike it, an object
    none of whose candidates held is no error: its ``successful()`` set is empty, and the
    caller decides (a shelf task cannot use that object). Imported (ACRONYM) objects get
    shelf grasps sampled on their mesh too: ACRONYM's grasps were not made for a shelf.
    """
    obj = load_object(name)
    grasps, _path, _cached = build_grasps(obj.asset, obj.decomposition, SHELF_GRASP_SETTINGS)
    return grasps
