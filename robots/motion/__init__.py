"""RAPID move instructions to a sampled joint trajectory, the way an ABB controller moves.

ABB's planner is proprietary; every behaviour that is ours is listed in ``robots/motion/MOTION.md``.
In short:

- **Joint moves** (MoveAbsJ, MoveJ): one phase-synchronised ruckig profile for all axes
  (from rest a straight line in joint space, every axis arrives together), velocity ≤
  max_velocity·Override, acceleration ≤ max_acceleration·Acc, jerk ≤ max_jerk·Ramp; the
  duration is at least (TCP path length)/v_tcp and (reorientation)/v_ori.
- **Linear moves** (MoveL, SpotL): TCP on a straight line, orientation by slerp; joint path
  from IK at dense knots (quintic spline); a jerk-limited time law of the path parameter
  whose limits vary along the path (a third-order TOPP on a grid: successive LPs in
  (ṡ², s̈), realised as quintics in time, checked densely against every joint limit, the
  torque bound and v_tcp, and slowed where it would break one); where it finds no law, the
  older law section by section under constant limits (counted).
- **Zones**: linear→linear corners are Cartesian (C³ septic blend from zone edge to zone
  edge); a joint move's zone is a hand-over to the next move's ruckig profile from the state
  at which the TCP enters the zone (onto the next line at the zone's far edge for a linear
  move). Fine points, SpotL (stop + weld dwell) and WaitTime stop the robot.
"""

from robots.lazy import lazy_exports

_EXPORTS = {
    "frame_matrix": "robots.motion.frames",
    "target_pose_base_tcp": "robots.motion.frames",
    "LinearPath": "robots.motion.linear_path",
    "plan_instructions": "robots.motion.planner",
    "plan_program": "robots.motion.planner",
    "speed_for_duration": "robots.motion.planner",
    "start_of_cycle": "robots.motion.planner",
    "MotionSettings": "robots.motion.settings",
    "PlannedInstruction": "robots.motion.trajectory",
    "Trajectory": "robots.motion.trajectory",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)


def __dir__() -> list[str]:
    return __all__
