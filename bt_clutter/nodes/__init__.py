"""Project node types."""
