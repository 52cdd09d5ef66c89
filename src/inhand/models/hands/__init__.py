"""inhand.models.hands."""
