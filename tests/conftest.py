"""Test-wide setup: offscreen rendering through EGL, as ``make test`` and the CLI set it, so any
subset of the tests renders the same way (no display on CI)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
