"""inhand.cli."""
