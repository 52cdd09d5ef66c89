"""inhand.kinematics."""
