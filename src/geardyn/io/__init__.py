"""Input and output at the edges: case files (TOML + pydantic) and results."""
