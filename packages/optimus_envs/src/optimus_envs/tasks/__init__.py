"""Task definitions: what is in the scene, how it starts, and what counts as success."""
