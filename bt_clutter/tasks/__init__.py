"""Task-specific node types (sorting, exploration)."""
