"""Experiments on the sensing suite: fiducial camera, tactile arrays, force sensors."""
