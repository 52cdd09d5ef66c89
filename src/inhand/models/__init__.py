"""inhand.models."""
