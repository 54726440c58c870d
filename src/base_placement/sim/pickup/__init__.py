"""The pickup behaviour: from where the base stands, turn in place, reach, grasp, lift, carry.

One behaviour for every approach (planner stand points and the baseline's fixed goal alike), so
the comparison is fair:

1. **Turn, and at most a bounded shuffle.** The base turns in place to put the arm plane through
   the object (yaw = bearing - asin(0.078 / D)), by at most ``max_turn_rad`` (20 deg). A larger
   turn means the stand point was not meant for this object: ``unreachable``. With
   ``base_slack_m`` > 0 (default 0: the base never drives), when no grasp is clear from where the
   base stands, the base may also move up to that far towards or away from the object (in 2 cm
   steps, nearest first), as a whole-body controller such as the real HSR's moves the base along
   with the arm: the base at the new place and the whole arm motion from there are checked
   statically, and the drive itself is watched for contacts like every other motion. The head
   is pointed at the object.
2. **Plan statically.** Top grasps are tried first (approach pitch 90 deg down to 45 deg: the
   real HSR's preferred grasp for small objects), then side grasps (pitch 0 to 30 deg). Each
   candidate is solved in closed form (:mod:`base_placement.sim.kinematics`) for pre-grasp
   (8 cm back along the approach), grasp, lift (+10 cm) and carry poses, and every pose *and*
   every interpolated step between them is checked on a scratch copy of the model: grasp-site
   error within 1 cm and no robot geom closer than ``clearance_m`` to a non-object world geom
   (table, legs, walls, chairs, clutter). The robot plans only with the *given* object
   position and size: object geoms (``object_*``) are invisible to the check, as a real robot
   only knows the object through perception. If no candidate passes: ``unreachable``.
3. **Execute in physics.** Joint-space interpolation on the position actuators (Cartesian straight
   lines for approach and lift, sampled every centimetre); open, approach, close (15 N per pad),
   lift 10 cm, retract to a carry pose keeping the hand's pitch, hold 1 s. Every physics step,
   ``data.contact`` is scanned: a robot geom penetrating (dist < 0) a non-object world geom is a
   ``collision`` (the pair is reported, the arm stops where it is). A segment that does not
   converge within its settle time, or a total simulated time above the budget, is ``timeout``.
4. **Judge honestly.** The object actually lifted is found in the model (the ``object_*`` geom
   nearest the given position). Success iff after the hold both finger pads touch it (or its
   centre lies in the gripper's closing region) and it is at least 5 cm above where it rested
   (``lift_height_m``); otherwise ``dropped``.

``seed`` drives the only random element, an optional per-joint calibration offset
(``joint_noise_std``, default 0): the same seed gives the same result; MuJoCo is deterministic.

``world`` needs only ``.model`` (``mujoco.MjModel``) and ``.data`` (``mujoco.MjData``) holding the
robot of :mod:`base_placement.sim.hsr`; an optional ``.spec`` that is an
:class:`~base_placement.sim.hsr.HSRSpec` is used if present.
Frames: map == MuJoCo world frame, SI units, z up.

The package: :mod:`.contract` (the world, tunables, result and a request's context),
:mod:`.planning` (step 2, static: :func:`static_grasp`, :func:`plan_grasp`, :func:`closing`) and
:mod:`.execution` (steps 1, 3 and 4 in physics: :func:`pickup`).
"""

from base_placement.sim.pickup.contract import (
    DEFAULT_OBJECT_SIZE,
    GraspKind,
    GraspPlan,
    PickupParams,
    PickupResult,
    PickupWorld,
    Reason,
)
from base_placement.sim.pickup.execution import pickup
from base_placement.sim.pickup.planning import closing, grasp_targets, plan_grasp, static_grasp

__all__ = ["DEFAULT_OBJECT_SIZE", "GraspKind", "GraspPlan", "PickupParams", "PickupResult", "PickupWorld",
           "Reason", "closing", "grasp_targets", "pickup", "plan_grasp", "static_grasp"]
