"""MuJoCo simulation backend: an HSR-like mobile manipulator at a dining table.

Robot model, kinematics and pickup live in ``hsr``, ``kinematics`` and ``pickup``; the room,
table, objects, camera, mapping, navigation and the ``SimRobot`` facade live in the other modules;
``workflow`` runs the demo and ``export`` writes a scene's files.

MuJoCo picks its GL backend when it is first imported, so importing this package selects
``MUJOCO_GL=egl`` (headless rendering) unless the user has chosen otherwise;
``MUJOCO_GL=disable`` makes the camera ray-cast instead.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
