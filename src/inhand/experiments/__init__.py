"""inhand.experiments."""
