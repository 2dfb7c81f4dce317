"""Thin ``optimus`` command line: every subcommand delegates to a workspace package."""
