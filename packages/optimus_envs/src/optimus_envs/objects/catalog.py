"""The procedural object catalog: 72 household objects, reproducible from one seed.

Each of the 18 categories in :mod:`optimus_envs.objects.shapes` gives four objects, named
``<category>_<index>`` (``mug_00`` ... ``sponge_03``). Every object is drawn from its own random
generator, seeded by (catalog seed, category, index), so:

* the same seed always gives the same meshes (the same :attr:`ObjectAsset.mesh_hash`), on any
  machine: training, evaluation and the cached convex decompositions all agree on geometry;
* changing, adding or reordering one category never changes the objects of another.

Masses come from the mesh volume times an *effective* density. The meshes are solid bodies:
a cereal box is a solid block, a soda can a solid cylinder. So a material's density here is the
real object's mass over its enclosed volume (a full can: about 850 kg/m^3), not the density of
its shell. Hollow vessels (mugs, bowls, vases) do have modelled walls and use real densities.

Tasks and training regimes refer to objects by name through :data:`OBJECT_SETS` (nested sets of
1, 19 and 72 objects) and :data:`TASK_OBJECTS` (the fixed object each task role uses). Shelf
tasks draw from :data:`SHELF_OBJECT_SETS` instead: the objects that can be taken off a shelf
from the side (49 of the 72).
"""

from __future__ import annotations

import functools
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import trimesh

from optimus_envs.errors import UnknownNameError
from optimus_envs.objects import shapes
from optimus_envs.objects.asset import RGBA, Material, ObjectAsset

CATALOG_SEED = 0
OBJECTS_PER_CATEGORY = 4
MASS_RANGE_KG = (0.03, 1.0)
"""Every catalog object's mass lies in this range: light enough for the Panda's 3 kg payload
with margin for grasp slip, heavy enough that contact solver noise cannot fling it."""

_MASS_MARGIN = 0.05  # clamped masses land this fraction inside MASS_RANGE_KG, never on its edge
_APPEARANCE_STREAM = 1  # extra seed word: colours and materials draw apart from the geometry

# Effective densities (kg/m^3) and sliding friction. ``rgba`` is a neutral default; each catalog
# object gets its own colour (see _appearance).
MATERIALS: dict[str, Material] = {
    m.name: m
    for m in (
        Material("ceramic", density=2000.0, friction=0.6, rgba=(0.92, 0.9, 0.86, 1.0)),
        Material("glass", density=2500.0, friction=0.5, rgba=(0.75, 0.88, 0.9, 0.6)),
        Material("plastic", density=1000.0, friction=0.55, rgba=(0.8, 0.3, 0.3, 1.0)),
        Material("wood", density=700.0, friction=0.7, rgba=(0.6, 0.42, 0.25, 1.0)),
        Material("wicker", density=450.0, friction=0.8, rgba=(0.72, 0.56, 0.34, 1.0)),
        Material("metal", density=2700.0, friction=0.45, rgba=(0.75, 0.75, 0.78, 1.0)),
        # Filled containers: (container + contents) mass over enclosed volume.
        Material("canned_drink", density=850.0, friction=0.45, rgba=(0.8, 0.1, 0.1, 1.0)),
        Material("bottled_liquid", density=950.0, friction=0.5, rgba=(0.3, 0.6, 0.9, 1.0)),
        Material("filled_jar", density=1100.0, friction=0.5, rgba=(0.6, 0.2, 0.2, 1.0)),
        Material("liquid_carton", density=950.0, friction=0.65, rgba=(0.95, 0.95, 0.95, 1.0)),
        Material("cardboard", density=250.0, friction=0.7, rgba=(0.8, 0.6, 0.3, 1.0)),
        # Foods and soft goods.
        Material("bread", density=250.0, friction=0.85, rgba=(0.78, 0.55, 0.3, 1.0)),
        Material("fruit", density=850.0, friction=0.6, rgba=(0.75, 0.1, 0.1, 1.0)),
        Material("foam", density=120.0, friction=1.0, rgba=(0.95, 0.85, 0.2, 1.0)),
        Material("magnet", density=2000.0, friction=0.7, rgba=(0.2, 0.5, 0.8, 1.0)),
    )
}

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class _Category:
    """How to make one category: its mesh generator, candidate materials and colour palette."""

    name: str
    make: Callable[[np.random.Generator], trimesh.Trimesh]
    materials: tuple[str, ...]
    palette: tuple[RGB, ...]


_WHITE, _CREAM, _BLACK = (0.93, 0.93, 0.92), (0.93, 0.88, 0.76), (0.12, 0.12, 0.13)
_RED, _BLUE, _GREEN = (0.75, 0.15, 0.12), (0.2, 0.35, 0.7), (0.25, 0.55, 0.3)
_YELLOW, _ORANGE, _BROWN = (0.92, 0.78, 0.2), (0.9, 0.5, 0.15), (0.55, 0.36, 0.2)
_GLAZES = (_WHITE, _CREAM, _BLACK, _RED, _BLUE, _GREEN, (0.45, 0.6, 0.75))
_PACKAGING = (_RED, _BLUE, _GREEN, _YELLOW, _ORANGE, _WHITE)

# Order does not matter (seeds come from category names), but keep it readable: vessels, solid
# round things, boxes and blocks, as in shapes.py.
_CATEGORIES: tuple[_Category, ...] = (
    _Category("mug", shapes.make_mug, ("ceramic",), _GLAZES),
    _Category("cup", shapes.make_cup, ("ceramic", "glass", "plastic"), _GLAZES),
    _Category("bowl", shapes.make_bowl, ("ceramic", "plastic", "wood"), _GLAZES),
    _Category("vase", shapes.make_vase, ("ceramic", "glass"), _GLAZES),
    _Category("pitcher", shapes.make_pitcher, ("ceramic", "plastic"), _GLAZES),
    _Category("basket", shapes.make_basket, ("wicker",), ((0.72, 0.56, 0.34), _BROWN)),
    _Category("cooking_pot", shapes.make_cooking_pot, ("metal",), ((0.75, 0.75, 0.78), _BLACK)),
    _Category("bottle", shapes.make_bottle, ("bottled_liquid",), (_BLUE, _GREEN, (0.7, 0.85, 0.9))),
    _Category("can", shapes.make_can, ("canned_drink",), (_RED, _BLUE, _GREEN, _YELLOW, _BLACK)),
    _Category("jar", shapes.make_jar, ("filled_jar",), (_RED, _ORANGE, _BROWN, _YELLOW)),
    _Category("apple", shapes.make_apple, ("fruit",), (_RED, (0.55, 0.75, 0.2), _YELLOW)),
    _Category("ketchup_bottle", shapes.make_ketchup_bottle, ("bottled_liquid",), (_RED, _YELLOW)),
    _Category("box", shapes.make_box, ("cardboard",), _PACKAGING),
    _Category("cereal_box", shapes.make_cereal_box, ("cardboard",), _PACKAGING),
    _Category("milk_carton", shapes.make_milk_carton, ("liquid_carton",), (_WHITE, _BLUE, _RED)),
    _Category("bread", shapes.make_bread, ("bread",), ((0.78, 0.55, 0.3), _BROWN)),
    _Category("sponge", shapes.make_sponge, ("foam",), (_YELLOW, _GREEN, _BLUE, _ORANGE)),
    _Category("magnet", shapes.make_magnet, ("magnet",), _PACKAGING),
)

CATEGORIES: tuple[str, ...] = tuple(category.name for category in _CATEGORIES)


def _object_name(category: str, index: int) -> str:
    return f"{category}_{index:02d}"


def _category_key(category: str) -> int:
    """A stable integer for a category name (CRC-32: the same in every process and version).

    Seeding by name rather than by position is what lets categories be added or reordered
    without changing any existing object.
    """
    return zlib.crc32(category.encode())


def _object_rng(seed: int, category: str, index: int, *stream: int) -> np.random.Generator:
    """The generator for one object; ``stream`` selects an independent sub-stream."""
    return np.random.default_rng([seed, _category_key(category), index, *stream])


def _appearance(rng: np.random.Generator, category: _Category) -> tuple[Material, RGBA]:
    """Pick the object's material from its category's list and jitter a palette colour."""
    material = MATERIALS[category.materials[rng.integers(len(category.materials))]]
    base = np.asarray(category.palette[rng.integers(len(category.palette))])
    rgb = np.clip(base + rng.uniform(-0.06, 0.06, size=3), 0.0, 1.0)
    alpha = material.rgba[3]  # glass stays translucent
    return material, (float(rgb[0]), float(rgb[1]), float(rgb[2]), alpha)


def _with_mass_in_range(material: Material, rgba: RGBA, volume: float) -> Material:
    """The object's own material: ``material`` in colour ``rgba``, density clamped for mass.

    A few draws fall outside :data:`MASS_RANGE_KG` at the material's nominal density (a
    small sponge is lighter than 30 g, a large aluminium pot heavier than 1 kg); for those the
    density is scaled so the mass sits just inside the range.
    """
    low, high = MASS_RANGE_KG
    low, high = low * (1 + _MASS_MARGIN), high * (1 - _MASS_MARGIN)
    mass = float(np.clip(volume * material.density, low, high))
    return Material(material.name, density=mass / volume, friction=material.friction, rgba=rgba)


def _make_object(seed: int, category: _Category, index: int) -> ObjectAsset:
    """Generate one catalog object: geometry and appearance from independent streams."""
    mesh = category.make(_object_rng(seed, category.name, index))
    appearance_rng = _object_rng(seed, category.name, index, _APPEARANCE_STREAM)
    material, rgba = _appearance(appearance_rng, category)
    return ObjectAsset(
        name=_object_name(category.name, index),
        category=category.name,
        mesh=mesh,
        material=_with_mass_in_range(material, rgba, float(mesh.volume)),
    )


def build_catalog(seed: int = CATALOG_SEED) -> tuple[ObjectAsset, ...]:
    """All 72 catalog objects for ``seed``, sorted by name.

    The result is cached per seed (building takes a fraction of a second). The assets are
    shared between callers, so treat their meshes as read-only: ``asset.mesh.copy()`` before
    any in-place trimesh operation such as ``apply_transform``.
    """
    # Normalise the key here: lru_cache would cache build_catalog() and build_catalog(0) apart.
    return _build_catalog(int(seed))


@functools.lru_cache(maxsize=8)
def _build_catalog(seed: int) -> tuple[ObjectAsset, ...]:
    assets = [
        _make_object(seed, category, index)
        for category in _CATEGORIES
        for index in range(OBJECTS_PER_CATEGORY)
    ]
    return tuple(sorted(assets, key=lambda asset: asset.name))


@functools.lru_cache(maxsize=8)
def _catalog_by_name(seed: int) -> Mapping[str, ObjectAsset]:
    return MappingProxyType({asset.name: asset for asset in build_catalog(seed)})


def catalog_object(name: str, seed: int = CATALOG_SEED) -> ObjectAsset:
    """The catalog object called ``name`` (e.g. ``"mug_00"``) for ``seed``.

    Raises:
        KeyError: ``name`` is not in the catalog; the message lists the valid names.
    """
    by_name = _catalog_by_name(int(seed))
    try:
        return by_name[name]
    except KeyError:
        valid = ", ".join(sorted(by_name))
        raise UnknownNameError(f"Unknown catalog object {name!r}. Valid names: {valid}.") from None


_ALL_NAMES = tuple(
    sorted(
        _object_name(category, index)
        for category in CATEGORIES
        for index in range(OBJECTS_PER_CATEGORY)
    )
)

# Nested training sets, 1 ⊂ 19 ⊂ 72: a single mug; the first object of every category plus a
# second mug; everything. The names do not depend on the seed, only the meshes do.
OBJECT_SETS: dict[str, tuple[str, ...]] = {
    "1": ("mug_00",),
    "19": tuple(sorted([_object_name(category, 0) for category in CATEGORIES] + ["mug_01"])),
    "72": _ALL_NAMES,
}

# The fixed object each task role uses. All are in the 19-object set, so a policy trained on
# it has seen every task object.
TASK_OBJECTS: dict[str, str] = {
    "basket": "basket_00",
    "vase": "vase_00",
    "magnet": "magnet_00",
    "cup": "cup_00",
    "milk_carton": "milk_carton_00",
    "soda_can": "can_00",
    "cereal_box": "cereal_box_00",
    "bread": "bread_00",
}

# Shelf tasks need objects the hand can take off a shelf from the side. The survey
# (benchmarks/object_library.py --shelf, results in benchmarks/results/object_library_shelf.md)
# validated shelf grasps for all 72 objects, 32 wanted per object out of at most 1500
# candidates. These 23 have fewer than SHELF_MIN_GRASPS, for reasons of shape: bowls and
# cooking pots are wider than the hand opens (74 mm) and can only be pinched by the rim,
# which takes a finger inside, from above; magnets (12 mm) and sponge_03 (26 mm) are lower
# than the hand and wrist are thick, so no candidate fits between the boards; most mugs,
# pitchers and baskets are too wide for their bodies and offer only their handles sideways
# (the handle grasps that held pinch 9 to 15 mm), which mostly turn in the hand. bread_01
# held 3 of 1500. Re-run the survey and update this list when the catalog, the shelf
# geometry or the grasp protocol changes (test_shelf_grasps.py checks the 19-object set).
SHELF_MIN_GRASPS = 8
_NO_SHELF_GRASPS = frozenset(
    {
        *(_object_name("bowl", i) for i in range(OBJECTS_PER_CATEGORY)),
        *(_object_name("cooking_pot", i) for i in range(OBJECTS_PER_CATEGORY)),
        *(_object_name("magnet", i) for i in range(OBJECTS_PER_CATEGORY)),
        "basket_00",  # 5 held
        "basket_02",  # 6
        "basket_03",  # 6
        "bread_01",  # 3
        "mug_00",  # 1
        "mug_01",  # 4
        "mug_03",  # 3
        "pitcher_01",  # 0
        "pitcher_02",  # 3
        "pitcher_03",  # 1
        "sponge_03",  # 0: 26 mm tall
    }
)
_SHELF_NAMES = tuple(name for name in _ALL_NAMES if name not in _NO_SHELF_GRASPS)


def _first_with_shelf_grasps(category: str, skip: tuple[str, ...] = ()) -> str | None:
    names = (_object_name(category, index) for index in range(OBJECTS_PER_CATEGORY))
    return next((n for n in names if n in _SHELF_NAMES and n not in skip), None)


def _shelf_nineteen() -> tuple[str, ...]:
    firsts = [_first_with_shelf_grasps(category) for category in CATEGORIES]
    chosen = [name for name in firsts if name is not None]
    for category in CATEGORIES:  # second objects, in catalog order, until there are 19
        if len(chosen) == 19:
            break
        second = _first_with_shelf_grasps(category, skip=tuple(chosen))
        if second is not None:
            chosen.append(second)
    return tuple(sorted(chosen))


SHELF_OBJECT_SETS: dict[str, tuple[str, ...]] = {
    "1": ("can_00",),
    "19": _shelf_nineteen(),
    "72": _SHELF_NAMES,
}
"""Nested object sets for the Shelf tasks, 1 ⊂ 19 ⊂ "72", of objects with at least
:data:`SHELF_MIN_GRASPS` (8) validated shelf grasps (horizontal approaches under the board
above; :func:`~optimus_envs.objects.library.load_shelf_grasps`).

- ``"1"``: ``can_00``, the soda can: the typical thing on a shelf, convex (one hull, so it
  simulates fast), 65 mm across (the hand opens to 74 mm), and graspable sideways at any
  height from 36 to 126 mm; 32 of 32 held out of 105 candidates.
- ``"19"``: as :data:`OBJECT_SETS`'s: the first object of every category that has one with
  shelf grasps (15 of the 18 categories: none of the bowls, cooking pots and magnets has),
  then the second such object of the first categories in catalog order (cup, vase, bottle,
  can) to make 19.
- ``"72"``: every qualifying catalog object, 49 of the 72 (the name keeps the training
  regime's; see :data:`_NO_SHELF_GRASPS` for the 23 left out and why). A Shelf task trained
  on "72" thus sees 49 objects from 15 categories; extending the catalog with shelf-friendly
  objects is the lead's call.
"""
