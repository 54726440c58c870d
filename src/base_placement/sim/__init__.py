"""MuJoCo simulation backend: an HSR-like mobile manipulator at a dining table.

Robot model, kinematics and pickup live in ``hsr``, ``kinematics`` and ``pickup``; the room,
table, objects, camera, mapping, navigation and the ``SimRobot`` facade live in the other modules.
"""
