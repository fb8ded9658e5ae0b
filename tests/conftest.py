"""Headless everywhere: MuJoCo must never look for a display in the tests."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")
