"""Registered environment classes, one per task family."""
