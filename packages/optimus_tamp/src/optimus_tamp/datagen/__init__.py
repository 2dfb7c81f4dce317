"""TAMP data generation into LeRobot v3 datasets (and robomimic-style HDF5)."""
