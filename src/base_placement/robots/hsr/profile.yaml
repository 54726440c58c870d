# The simulator's HSR-like robot (Toyota HSR's round base, lift-and-flex arm reaching forward in a
# plane 0.078 m to the left of the base centre). These values are the planner's defaults.
name: hsr
description: Toyota HSR-like robot (round base, forward lift-and-flex arm), as simulated here
robot_radius: 0.22
footprint_padding: 0.03
drive: holonomic
body_height: 1.35
arm:
  direction: 0.0
  mount: [0.141, 0.078]
reach_model: reach.npz
head_camera_frame: head_rgbd_sensor_rgb_frame
d_min: 0.50
d_max: 0.75
