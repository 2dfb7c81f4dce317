"""The household object library: procedural meshes, convex decompositions and grasp sets."""
