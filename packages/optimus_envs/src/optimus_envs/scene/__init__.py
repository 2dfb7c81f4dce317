"""Scene elements (table, platforms, blocks, cameras) and the builder that adds them to a spec."""
