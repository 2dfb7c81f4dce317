"""ACRONYM grasp files and ShapeNetSem meshes: schema, TCP frame conversion and import.

The real data sets cannot be shipped, so the tests build a small dataset in their exact layout
from our own meshes: written in ShapeNetSem's native axes (z-up by default, y-up where
``metadata.csv`` says so), off-centre and in file units (scale != 1), with grasps defined on
known geometry. Importing it must give back upright, centred objects whose grasps still touch
the same places.
"""

import hashlib
import logging
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from optimus_envs.objects.acronym import (
    ACRONYM_REQUIRED_KEYS,
    ACRONYM_TCP_OFFSET,
    APPROACH_MODE_ATTR,
    APPROACHES_KEY,
    GraspSet,
    acronym_from_tcp,
    read_acronym_h5,
    tcp_from_acronym,
    write_acronym_h5,
)
from optimus_envs.objects.shapenet import (
    ACRONYM_DIR_ENV_VAR,
    SHAPENET_DIR_ENV_VAR,
    load_shapenet_assets,
    shapenet_dirs,
)

PAD_DEPTH = 0.02  # m of object between the TCP and the surface it is approached through


def _tcp(position, closing, approach) -> np.ndarray:
    """A TCP pose in our convention: +z approach, fingers closing along +-y."""
    closing, approach = np.asarray(closing, float), np.asarray(approach, float)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(closing, approach), closing, approach])
    pose[:3, 3] = position
    return pose


def _side_grasp(surface_distance: float, angle: float, height: float) -> np.ndarray:
    """Horizontal grasp through the surface ``surface_distance`` from the z axis at ``angle``."""
    outward = np.array([np.cos(angle), np.sin(angle), 0.0])
    tangent = np.array([-np.sin(angle), np.cos(angle), 0.0])
    position = (surface_distance - PAD_DEPTH) * outward + [0.0, 0.0, height]
    return _tcp(position, tangent, -outward)


@dataclass(frozen=True)
class Model:
    """One test object: upright geometry with grasps, and how its files store it."""

    category: str
    mesh: trimesh.Trimesh  # upright, centred, min z = 0, metres
    grasps: np.ndarray  # (N, 4, 4) TCP poses in that frame; the first is top-down
    success: np.ndarray
    scale: float  # metres per file unit
    native_from_upright: np.ndarray  # rigid, into the file's axes (before dividing by scale)
    y_up: bool  # declared in metadata.csv
    density: float | None
    mass: float = 0.3

    @property
    def model_id(self) -> str:
        return hashlib.md5(self.category.encode()).hexdigest()


def _cup() -> trimesh.Trimesh:
    outer = trimesh.creation.cylinder(radius=0.04, height=0.1)
    inner = trimesh.creation.cylinder(radius=0.035, height=0.1)
    inner.apply_translation([0.0, 0.0, 0.006])  # leaves a 6 mm floor
    cup = trimesh.boolean.difference([outer, inner], engine="manifold")
    cup.apply_translation([0.0, 0.0, 0.05])
    return cup


def _native(yaw: float, offset, y_up: bool) -> np.ndarray:
    transform = trimesh.transformations.rotation_matrix(yaw, [0, 0, 1])
    if y_up:  # upright +z becomes the file's +y, as for a y-up model
        transform = trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]) @ transform
    transform[:3, 3] = offset
    return transform


def _models() -> list[Model]:
    box = trimesh.creation.box([0.06, 0.03, 0.2])
    box.apply_translation([0.0, 0.0, 0.1])
    bottle = trimesh.creation.cylinder(radius=0.03, height=0.12, sections=64)
    bottle.apply_translation([0.0, 0.0, 0.06])
    down = [0.0, 0.0, -1.0]
    return [
        Model(
            category="Book",
            mesh=box,
            grasps=np.stack(
                [
                    _tcp([0.0, 0.0, 0.2 - PAD_DEPTH], [0, 1, 0], down),
                    _tcp([0.03 - PAD_DEPTH, 0.0, 0.1], [0, 1, 0], [-1, 0, 0]),
                ]
            ),
            success=np.array([1.0, 0.0]),
            scale=0.0254,
            native_from_upright=_native(0.3, [1.0, -2.0, 0.5], y_up=True),
            y_up=True,
            density=600.0,
        ),
        Model(
            category="Bottle",
            mesh=bottle,
            grasps=np.stack(
                [
                    _tcp([0.0, 0.0, 0.12 - PAD_DEPTH], [1, 0, 0], down),
                    _side_grasp(0.03 * np.cos(np.pi / 64), np.pi / 64, 0.06),
                ]
            ),
            success=np.array([1.0, 1.0]),
            scale=0.001,
            native_from_upright=_native(-1.1, [0.2, 0.1, 0.05], y_up=False),
            y_up=False,
            density=None,  # derived from mass / volume on import
        ),
        Model(
            category="Mug",
            mesh=_cup(),
            # Top-down onto the rim: the TCP sits inside the 5 mm wall, fingers either side.
            grasps=np.stack([_tcp([0.0375, 0.0, 0.1 - PAD_DEPTH], [1, 0, 0], down)]),
            success=np.array([1.0]),
            scale=0.01,
            native_from_upright=_native(2.0, [-0.3, 0.4, 0.2], y_up=True),
            y_up=True,
            density=1100.0,
        ),
    ]


def _write_model(shapenet_dir: Path, acronym_dir: Path, model: Model) -> Path:
    mesh_file = f"meshes/{model.category}/{model.model_id}.obj"
    native = model.mesh.copy()
    native.apply_transform(model.native_from_upright)
    native.apply_scale(1.0 / model.scale)  # into file units
    (shapenet_dir / mesh_file).parent.mkdir(parents=True, exist_ok=True)
    native.export(shapenet_dir / mesh_file)
    grasp_file = acronym_dir / "grasps" / f"{model.category}_{model.model_id}_{model.scale!r}.h5"
    grasp_file.parent.mkdir(parents=True, exist_ok=True)
    grasps = GraspSet(model.native_from_upright @ model.grasps, model.success)
    write_acronym_h5(
        grasp_file, grasps, mesh_file, model.scale, model.mass, 0.8, density=model.density
    )
    return grasp_file


def _write_metadata(shapenet_dir: Path, models: list[Model]) -> None:
    # ShapeNetSem's metadata.csv escapes the commas inside vectors with backslashes.
    lines = ["fullId,category,wnsynset,wnlemmas,up,front,name,tags"]
    for model in models:
        up = r"0\,1\,0" if model.y_up else r"0\,0\,1"
        lines.append(f"wss.{model.model_id},{model.category},,,{up},0\\,0\\,1,{model.category},")
    (shapenet_dir / "metadata.csv").write_text("\n".join(lines) + "\n")


@pytest.fixture
def dataset(tmp_path, monkeypatch) -> tuple[Path, Path, list[Model]]:
    shapenet_dir, acronym_dir = tmp_path / "shapenetsem", tmp_path / "acronym"
    shapenet_dir.mkdir()
    acronym_dir.mkdir()
    models = _models()
    for model in models:
        _write_model(shapenet_dir, acronym_dir, model)
    _write_metadata(shapenet_dir, models)
    monkeypatch.setenv(SHAPENET_DIR_ENV_VAR, str(shapenet_dir))
    monkeypatch.setenv(ACRONYM_DIR_ENV_VAR, str(acronym_dir))
    return shapenet_dir, acronym_dir, models


def _exit_distance(mesh: trimesh.Trimesh, origin: np.ndarray, direction: np.ndarray) -> float:
    """Distance from a point inside ``mesh`` to where a ray from it leaves the surface."""
    hits, _, _ = mesh.ray.intersects_location([origin], [direction])
    return float(np.min(np.linalg.norm(hits - origin, axis=1)))


def test_imported_objects_are_upright_and_grasps_touch_the_same_places(dataset):
    dirs = shapenet_dirs()
    assert dirs is not None
    loaded = load_shapenet_assets(*dirs)
    by_category = {asset.category: (asset, grasps) for asset, grasps in loaded}
    models = {model.category.lower(): model for model in dataset[2]}
    assert sorted(by_category) == sorted(models)  # sorted file order: book, bottle, mug
    for category, (asset, grasps) in by_category.items():
        model = models[category]
        mesh = asset.mesh
        assert asset.name == f"{category}_{model.model_id[:8]}"
        assert (asset.source, asset.source_id) == ("shapenet", model.model_id)
        assert mesh.is_watertight
        low, high = mesh.bounds
        assert low[2] == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose((low[:2] + high[:2]) / 2, 0.0, atol=1e-9)
        # Upright again: the height is the upright height, whatever the file's axes were.
        assert high[2] - low[2] == pytest.approx(model.mesh.extents[2], abs=1e-9)
        assert mesh.volume == pytest.approx(model.mesh.volume, rel=1e-6)
        np.testing.assert_array_equal(grasps.success, model.success)
        assert len(grasps) == len(model.grasps)
        for imported, original in zip(grasps.transforms, model.grasps, strict=True):
            tcp, approach, closing = imported[:3, 3], imported[:3, 2], imported[:3, 1]
            assert mesh.contains([tcp])[0]
            assert np.all(tcp >= low - 1e-9) and np.all(tcp <= high + 1e-9)
            # Same height, same distance from the axis, same tilt: only a yaw may differ.
            assert tcp[2] == pytest.approx(original[2, 3], abs=1e-9)
            assert np.linalg.norm(tcp[:2]) == pytest.approx(
                np.linalg.norm(original[:2, 3]), abs=1e-9
            )
            assert approach[2] == pytest.approx(original[2, 2], abs=1e-9)
            assert closing[2] == pytest.approx(original[2, 1], abs=1e-9)
            # Backing out along the approach leaves the object where the grasp went in.
            # (1e-4: the bottle is a 64-gon, its faces a little inside the radius)
            assert _exit_distance(mesh, tcp, -approach) == pytest.approx(PAD_DEPTH, abs=1e-4)
        top_down = grasps.transforms[0]
        np.testing.assert_allclose(top_down[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)


def test_material_comes_from_the_file(dataset):
    loaded = {asset.category: asset for asset, _ in load_shapenet_assets(*dataset[:2])}
    assert loaded["book"].material.density == pytest.approx(600.0)
    assert loaded["book"].material.friction == pytest.approx(0.8)
    # No density in the file: it is the one that gives ACRONYM's mass for this mesh.
    assert loaded["bottle"].mass == pytest.approx(0.3, rel=1e-9)


def test_categories_and_limit_select_files(dataset):
    only_mugs = load_shapenet_assets(*dataset[:2], categories=("mug",))
    assert [asset.category for asset, _ in only_mugs] == ["mug"]
    first = load_shapenet_assets(*dataset[:2], limit=1)
    assert [asset.category for asset, _ in first] == ["book"]
    assert first[0][1].successful().success.tolist() == [1.0]


def test_non_watertight_mesh_is_skipped_with_a_warning(dataset, caplog):
    shapenet_dir, acronym_dir, _ = dataset
    open_box = trimesh.creation.box([0.05, 0.05, 0.05])
    open_box.update_faces(np.arange(len(open_box.faces)) != 0)  # a hole
    model = Model(
        category="Broken",
        mesh=open_box,
        grasps=np.eye(4)[None],
        success=np.array([0.0]),
        scale=0.01,
        native_from_upright=np.eye(4),
        y_up=False,
        density=500.0,
    )
    grasp_file = _write_model(shapenet_dir, acronym_dir, model)
    with caplog.at_level(logging.WARNING):
        loaded = load_shapenet_assets(shapenet_dir, acronym_dir)
    assert "broken" not in {asset.category for asset, _ in loaded}
    assert len(loaded) == 3
    assert str(grasp_file) in caplog.text and "watertight" in caplog.text


def test_written_file_has_acronyms_schema(tmp_path):
    path = tmp_path / "Mug_0123_0.01.h5"
    grasps = GraspSet(np.stack([np.eye(4)] * 3), np.array([1.0, 0.0, 1.0]))
    write_acronym_h5(path, grasps, "meshes/Mug/0123.obj", 0.01, 0.2, 0.5, density=900.0)
    with h5py.File(path, "r") as f:
        for key in ACRONYM_REQUIRED_KEYS:
            assert isinstance(f[key], h5py.Dataset), key
        assert f["grasps/transforms"].shape == (3, 4, 4)
        assert f["grasps/transforms"].dtype == np.float64
        assert f["grasps/qualities/flex/object_in_gripper"].shape == (3,)
        for key in ("object/scale", "object/mass", "object/friction", "object/density"):
            assert f[key].shape == () and f[key].dtype == np.float64, key
        for key, value in (("object/file", "meshes/Mug/0123.obj"), ("gripper/type", "panda")):
            assert f[key].shape == ()
            assert h5py.check_string_dtype(f[key].dtype) is not None
            assert f[key][()] == value.encode()  # h5py 3 reads strings as bytes, like ACRONYM's
        # Stored as hand poses, not TCP poses.
        np.testing.assert_allclose(f["grasps/transforms"][0, :3, 3], [0, 0, -ACRONYM_TCP_OFFSET])


def test_write_read_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(7)
    poses = np.tile(np.eye(4), (20, 1, 1))
    poses[:, :3, :3] = Rotation.random(20, random_state=3).as_matrix()
    poses[:, :3, 3] = rng.uniform(-0.2, 0.2, (20, 3))
    grasps = GraspSet(poses, rng.integers(0, 2, 20).astype(float), rng.uniform(0, 0.08, 20))
    shaking = rng.uniform(0, 0.01, 20)
    path = tmp_path / "Bowl_abcd_0.5.h5"
    write_acronym_h5(
        path,
        grasps,
        "meshes/Bowl/abcd.obj",
        0.5,
        0.1,
        1.0,
        extra_qualities={"object_motion_during_shaking_linear": shaking},
    )
    read, info = read_acronym_h5(path)
    assert np.max(np.abs(read.transforms - grasps.transforms)) < 1e-12
    np.testing.assert_array_equal(read.success, grasps.success)
    np.testing.assert_array_equal(read.widths, grasps.widths)
    assert info.mesh_file == "meshes/Bowl/abcd.obj"
    assert (info.scale, info.mass, info.friction, info.density) == (0.5, 0.1, 1.0, None)
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(
            f["grasps/qualities/flex/object_motion_during_shaking_linear"][()], shaking
        )


def _random_poses(count: int, seed: int) -> np.ndarray:
    poses = np.tile(np.eye(4), (count, 1, 1))
    poses[:, :3, :3] = Rotation.random(count, random_state=seed).as_matrix()
    poses[:, :3, 3] = np.random.default_rng(seed).uniform(-0.2, 0.2, (count, 3))
    return poses


def test_round_trip_keeps_approaches_and_the_approach_mode(tmp_path):
    grasps = GraspSet(_random_poses(12, 5), np.ones(12), approach_mode="horizontal")
    path = tmp_path / "Can_abcd_1.0.h5"
    write_acronym_h5(path, grasps, "meshes/Can/abcd.obj", 1.0, 0.3, 0.5)
    with h5py.File(path, "r") as f:
        stored = f[APPROACHES_KEY][()]
        assert stored.shape == (12, 3) and f[APPROACHES_KEY].dtype == np.float64
        assert f.attrs[APPROACH_MODE_ATTR] == "horizontal"
        # The hand's +z in ACRONYM's frame: the same direction as our TCP's.
        np.testing.assert_allclose(stored, f["grasps/transforms"][:, :3, 2], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(stored, axis=1), 1.0, atol=1e-12)
    read, _ = read_acronym_h5(path)
    assert read.approach_mode == "horizontal"
    np.testing.assert_allclose(read.approaches, grasps.approaches, atol=1e-12)
    # Subsets and frame changes keep the mode; approaches turn with the frame.
    assert read.successful().approach_mode == "horizontal"
    yaw = np.eye(4)
    yaw[:3, :3] = Rotation.from_euler("z", 0.7).as_matrix()
    turned = read.transformed(yaw)
    assert turned.approach_mode == "horizontal"
    np.testing.assert_allclose(turned.approaches, read.approaches @ yaw[:3, :3].T, atol=1e-12)


def test_files_without_approaches_still_load(tmp_path):
    """Optimus files from before the approaches, and real ACRONYM files, have neither the
    dataset nor the attribute: the approaches come from the transforms, the mode is "any"."""
    grasps = GraspSet(_random_poses(6, 9), np.array([1.0, 0.0, 1.0, 1.0, 0.0, 1.0]))
    path = tmp_path / "Mug_0123_0.01.h5"
    write_acronym_h5(path, grasps, "meshes/Mug/0123.obj", 0.01, 0.2, 0.5)
    with h5py.File(path, "a") as f:
        del f[APPROACHES_KEY]
        del f.attrs[APPROACH_MODE_ATTR]
    read, _ = read_acronym_h5(path)
    assert read.approach_mode == "any"
    np.testing.assert_allclose(read.approaches, grasps.transforms[:, :3, 2], atol=1e-12)


def test_an_unknown_approach_mode_is_rejected(tmp_path):
    with pytest.raises(ValueError, match="approach_mode"):
        GraspSet(np.eye(4)[None], np.ones(1), approach_mode="sideways")
    path = tmp_path / "Mug_0123_0.01.h5"
    write_acronym_h5(path, GraspSet(np.eye(4)[None], np.ones(1)), "meshes/Mug/0123.obj", 1, 1, 1)
    with h5py.File(path, "a") as f:
        f.attrs[APPROACH_MODE_ATTR] = "sideways"
    with pytest.raises(ValueError, match=APPROACH_MODE_ATTR):
        read_acronym_h5(path)


def test_tcp_frame_matches_acronyms_gripper():
    tcp = tcp_from_acronym(np.eye(4))
    np.testing.assert_allclose(tcp[:3, 3], [0.0, 0.0, ACRONYM_TCP_OFFSET])
    np.testing.assert_allclose(tcp[:3, 2], [0.0, 0.0, 1.0])  # approach unchanged
    # ACRONYM's marker fingers (acronym_tools.create_gripper_marker) at pad-centre height
    # lie on our TCP's y axis, where our fingers close.
    for x in (0.041, -0.041):
        finger = np.linalg.inv(tcp) @ [x, 0.0, ACRONYM_TCP_OFFSET, 1.0]
        np.testing.assert_allclose(finger[[0, 2]], 0.0, atol=1e-12)
        assert abs(finger[1]) == pytest.approx(0.041)
    np.testing.assert_allclose(acronym_from_tcp(tcp), np.eye(4), atol=1e-15)


def _corrupt(path: Path, key: str, data=None) -> None:
    with h5py.File(path, "a") as f:
        del f[key]
        if data is not None:
            f.create_dataset(key, data=data)


@pytest.mark.parametrize(
    ("key", "data"),
    [
        ("grasps/transforms", None),
        ("grasps/qualities/flex/object_in_gripper", None),
        ("object/file", None),
        ("object/scale", None),
        ("grasps/transforms", np.zeros((2, 3, 4))),
        ("grasps/qualities/flex/object_in_gripper", np.ones(5)),
        ("object/scale", np.ones(3)),
        ("grasps/approaches", np.ones((2, 2))),
        # Approaches that contradict the poses (here: sideways, the poses point along +z).
        ("grasps/approaches", np.tile([1.0, 0.0, 0.0], (2, 1))),
    ],
)
def test_corrupt_file_names_the_key(tmp_path, key, data):
    path = tmp_path / "Mug_0123_0.01.h5"
    grasps = GraspSet(np.stack([np.eye(4)] * 2), np.array([1.0, 0.0]))
    write_acronym_h5(path, grasps, "meshes/Mug/0123.obj", 0.01, 0.2, 0.5)
    _corrupt(path, key, data)
    with pytest.raises(ValueError, match=key) as error:
        read_acronym_h5(path)
    assert str(path) in str(error.value)


def test_import_raises_on_a_corrupt_grasp_file(dataset):
    shapenet_dir, acronym_dir, _ = dataset
    grasp_file = sorted((acronym_dir / "grasps").glob("Mug_*.h5"))[0]
    _corrupt(grasp_file, "object/mass")
    with pytest.raises(ValueError, match="object/mass"):
        load_shapenet_assets(shapenet_dir, acronym_dir)


def test_unset_env_vars_mean_no_shapenet(monkeypatch, tmp_path):
    monkeypatch.delenv(SHAPENET_DIR_ENV_VAR, raising=False)
    monkeypatch.delenv(ACRONYM_DIR_ENV_VAR, raising=False)
    assert shapenet_dirs() is None
    monkeypatch.setenv(SHAPENET_DIR_ENV_VAR, str(tmp_path))
    assert shapenet_dirs() is None  # the ACRONYM one is still unset


def test_missing_dir_names_the_variable(monkeypatch, tmp_path):
    monkeypatch.setenv(SHAPENET_DIR_ENV_VAR, str(tmp_path))
    monkeypatch.setenv(ACRONYM_DIR_ENV_VAR, str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match=ACRONYM_DIR_ENV_VAR):
        shapenet_dirs()


@pytest.fixture
def shapenet_library(dataset, tmp_path, monkeypatch):
    """The object library switched to the imported dataset (caches cleared both ways)."""
    from optimus_envs.objects import library

    monkeypatch.setenv("OPTIMUS_CACHE_DIR", str(tmp_path / "cache"))
    caches = (
        library.library_source,
        library.load_object,
        library.load_grasps,
        library.load_shelf_grasps,
    )
    for cache in caches:
        cache.cache_clear()
    yield library
    for cache in caches:
        cache.cache_clear()


def test_the_library_serves_imported_objects_with_revalidated_grasps(shapenet_library, dataset):
    _, _, models = dataset
    library = shapenet_library
    assert "ShapeNet" in library.library_source().description
    names = sorted(library.library_assets())
    assert len(names) == len(models) and all(
        a.source == "shapenet" for a in library.library_assets().values()
    )
    assert library.object_set("1") == (names[0],)
    held = []
    for name in names:
        source = library.library_source().dataset_grasps[name]
        try:
            grasps = library.load_object(name).grasps  # our physics test of the dataset's
        except RuntimeError as error:  # successful grasps; none may hold with our gripper
            assert "no grasp that holds" in str(error)
            continue
        assert len(grasps) == len(source.successful())
        np.testing.assert_allclose(grasps.transforms, source.successful().transforms)
        held.append(name)
    assert any(name.startswith("bottle") for name in held)
