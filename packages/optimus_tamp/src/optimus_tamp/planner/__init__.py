"""The TAMP solver: optimistic problems, skeleton binding and the anytime loop."""
