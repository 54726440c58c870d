"""Shared fixtures: a small synthetic dining-room scene (160 x 120 camera) and its grid."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from base_placement.synthetic import dining_scene, scene_cloud, scene_grid


@pytest.fixture(scope="session")
def small_scene():
    scene = dining_scene(seed=3, width=160, height=120)
    return scene, scene_cloud(scene), scene_grid(scene)


@pytest.fixture()
def rng():
    return np.random.default_rng(1234)
