"""Geometry for the streams: kinematics, grasps, placements, collisions, motions, timing."""
