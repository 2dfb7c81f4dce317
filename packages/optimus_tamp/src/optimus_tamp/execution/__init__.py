"""Executing TAMP plans in the env: the TampExpert wrapper."""
