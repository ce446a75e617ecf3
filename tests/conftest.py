"""Test-wide settings: headless MuJoCo rendering, one torch thread (CI has 2 cores)."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import torch  # noqa: E402

torch.set_num_threads(1)
