"""Arm controllers (action -> joint targets), the joint servo, and the binary gripper."""
