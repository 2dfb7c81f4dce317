"""The Franka Panda as a MuJoCo model."""
