"""inhand.models.rigs: test and calibration fixtures built with MjSpec."""
