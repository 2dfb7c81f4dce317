"""Optimus TAMP expert."""
