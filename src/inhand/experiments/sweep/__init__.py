"""inhand.experiments.sweep: grids of settings, their tables and figures."""
