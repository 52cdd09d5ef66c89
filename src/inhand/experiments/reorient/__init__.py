"""inhand.experiments.reorient."""
