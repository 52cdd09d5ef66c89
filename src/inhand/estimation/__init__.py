"""inhand.estimation."""
