"""inhand.models.arms."""
