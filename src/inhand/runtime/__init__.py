"""inhand.runtime."""
