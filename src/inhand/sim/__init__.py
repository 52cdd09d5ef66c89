"""inhand.sim."""
