# Hello Robot Stretch 3 (SE3, DexWrist 3, standard gripper), from the URDF of the PyPI package
# hello-robot-stretch-urdf 0.1.2: the base_link mesh spans x -0.276..0.048, y -0.170..0.171 m
# (base_link's origin is near the front, between the drive wheels); the lift and the telescoping
# arm reach along base -y, the gripper working in the vertical plane x = -0.0213 m. The paper
# strategy's band: the reach model's top grasps reach 0.20-0.64 m, side grasps 0.50-0.93 m.
name: stretch3
description: Hello Robot Stretch 3 (box base, telescoping arm reaching to the base's right)
# The footprint: the base mesh and the stowed wrist, which overhangs it at the front right
# (x to 0.067, y to -0.194 m in base_link); padded by 3 cm, as the HSR's, since the map check
# looks at the centres of 5 cm cells.
footprint: [[0.07, 0.171], [0.07, -0.195], [-0.276, -0.195], [-0.276, 0.171]]
footprint_padding: 0.03
drive: differential
body_height: 1.41
# The body above the base (robots/stretch3/body.py measures it): stowed, the base is 0.171 m high
# and the lift's carriage, the retracted arm and the folded wrist sit over it up to 0.512 m; above
# 0.52 m stand the mast and the head, and the lift carries the carriage, arm and wrist up the mast
# during a pickup. So above 0.52 m the body is their column (with 1 cm to spare inside the base's
# outline): the base's corner behind the arm may stand under a table top.
upper_body:
  - above: 0.52
    footprint: [[0.07, 0.171], [0.07, -0.195], [-0.152, -0.195], [-0.152, -0.01], [-0.268, -0.01],
                [-0.268, 0.171]]
arm:
  direction: -1.5707963267948966
  mount: [-0.0213, -0.30]
reach_model: reach.npz
head_camera_frame: camera_color_optical_frame
d_min: 0.30
d_max: 0.95
