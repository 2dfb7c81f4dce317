"""The symbolic layer: the PDDL domain, grounding, and our own cost-optimal forward search."""
