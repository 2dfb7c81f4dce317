"""Robot asset files: where they live and how their visual meshes are prepared."""
