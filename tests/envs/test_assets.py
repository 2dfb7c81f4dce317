"""Robot assets: located, converted once, cached by content hash, failing clearly if absent."""

import shutil

import pytest

from optimus_envs.assets.cache import CACHE_ENV_VAR
from optimus_envs.assets.panda_files import MissingAssetError, find_panda_files
from optimus_envs.assets.visual_meshes import load_visual_parts


def test_panda_files_are_found():
    files = find_panda_files()
    assert files.urdf.is_file() and files.srdf.is_file()
    assert any(files.collision_mesh_dir.glob("*.stl"))


def test_missing_description_names_the_fix(tmp_path):
    with pytest.raises(MissingAssetError, match="pip install 'example-robot-data"):
        find_panda_files(search_roots=[tmp_path])


def test_incomplete_description_names_the_fix(tmp_path):
    root = tmp_path / "panda"
    (root / "urdf").mkdir(parents=True)
    shutil.copy(find_panda_files().urdf, root / "urdf" / "panda.urdf")
    with pytest.raises(MissingAssetError, match="incomplete"):
        find_panda_files(search_roots=[root])


def test_visual_meshes_are_decimated_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV_VAR, str(tmp_path))
    visual_dir = find_panda_files().visual_mesh_dir
    parts = load_visual_parts(visual_dir)
    assert set(parts) >= {"link0", "link7", "hand", "finger"}
    total_faces = sum(p.num_faces for link in parts.values() for p in link)
    assert 5_000 < total_faces < 25_000  # about 10% of the 134k source triangles
    cache_dirs = list((tmp_path / "panda_visual").iterdir())
    assert len(cache_dirs) == 1
    obj = parts["link0"][0].obj_path
    stamp = obj.stat().st_mtime_ns
    again = load_visual_parts(visual_dir)
    assert again == parts and obj.stat().st_mtime_ns == stamp  # read, not rebuilt
    # Other settings get their own cache entry instead of reusing this one.
    load_visual_parts(visual_dir, keep_fraction=0.2)
    assert len(list((tmp_path / "panda_visual").iterdir())) == 2


def test_changed_sources_get_a_new_cache_entry(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV_VAR, str(tmp_path / "cache"))
    sources = tmp_path / "visual"
    shutil.copytree(find_panda_files().visual_mesh_dir, sources)
    load_visual_parts(sources)
    (sources / "finger.dae").unlink()
    shutil.copy(sources / "hand.dae", sources / "finger.dae")
    load_visual_parts(sources)
    assert len(list((tmp_path / "cache" / "panda_visual").iterdir())) == 2
