# One stand point tried by Algorithm 1 (map frame, metres, radians).
geometry_msgs/Point position   # the stand point (z = 0)
float64 direction              # bearing of the radial direction from the object
float64 distance               # distance from the object's centre
string[] reasons               # checks it failed: "map", "body", "arm" (empty: accepted)
int32 body_points              # cloud points in its body box
int32 arm_points               # cloud points in its arm corridor
