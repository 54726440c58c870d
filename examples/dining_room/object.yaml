position:
- 0.2
- -0.2
- 0.79
size:
- 0.05
- 0.1
robot_pose:
- 1.5
- -2.0
- 2.0
