"""The household object library: procedural meshes, convex decompositions and grasp sets.

One concept per module:

- :mod:`~optimus_envs.objects.asset`: ``ObjectAsset`` (mesh, material) and ``mesh_hash``.
- :mod:`~optimus_envs.objects.shapes`: one generator per category (manifold3d solids).
- :mod:`~optimus_envs.objects.catalog`: the 72 seeded objects, the named sets 1/19/72 and
  the shelf sets (objects with shelf grasps).
- :mod:`~optimus_envs.objects.decomposition`: CoACD convex parts, cached by mesh hash.
- :mod:`~optimus_envs.objects.shelf`: the shelf that shelf grasps are built for.
- :mod:`~optimus_envs.objects.grasp_sampling`: antipodal grasp candidates on a mesh, from
  any side or (shelf grasps) horizontally.
- :mod:`~optimus_envs.objects.gripper_model`: the env's Panda hand as a floating gripper.
- :mod:`~optimus_envs.objects.grasp_validation`: the MuJoCo close-lift-shake test, on a
  table or inside a shelf.
- :mod:`~optimus_envs.objects.acronym`: grasp sets in ACRONYM's HDF5 layout.
- :mod:`~optimus_envs.objects.shapenet`: real ShapeNet meshes with ACRONYM grasps.
- :mod:`~optimus_envs.objects.library_object`: ``LibraryObject``, the data a scene uses.
- :mod:`~optimus_envs.objects.build`: decomposition plus validated grasp file per object.
- :mod:`~optimus_envs.objects.library`: ``load_object`` / ``load_grasps`` /
  ``load_shelf_grasps``, built on first use and cached; ``object_set``.
- :mod:`~optimus_envs.objects.cli`: ``optimus-objects build [--shelf]`` and ``list``.
"""
