"""inhand.viz."""
