# Whole-body differential IK of the tracking node (balance_estimators/control/whole_body_ik.py).
# Units: s, 1/s (gains), rad, rad/s, m.
tracking_node:
  ros__parameters:
    robot_model: "biped"          # bundled model name or MJCF path
    dt: 0.005                     # s, control period = IK integration step
    damping: 0.01                 # damped pseudo-inverse lambda
    rank_tolerance: 1.0e-6        # relative singular-value cut-off of the null-space projectors
    foot_gain: 40.0               # 1/s, feet pose tasks (priority 1)
    com_gain: 15.0                # 1/s, COM task (horizontal: priority 2)
    pelvis_gain: 10.0             # 1/s, pelvis orientation (priority 2)
    posture_gain: 2.0             # 1/s, joint posture (priority 3)
    posture_weight: 0.1           # scale of the posture rows
    max_joint_velocity: 12.0      # rad/s
    limit_margin: 0.01            # rad inside the joint limits
    max_reference_deviation: 0.35 # rad, |q_ref - q_measured| bound
    feet_residual_tolerance: 0.05 # feet residual above which INFEASIBLE is flagged
    linearize_at: "internal"      # internal (measured base + q_ref) | measured
    com_height_priority: 3        # 2 = COM height with the horizontal COM, 3 = with the posture
    base_weight: 10.0             # cost of base velocity vs joint velocity (weighted min norm)
    swing_foot_priority: 3        # 1 = swing foot with the stance foot, 3 = after COM/pelvis (no hop)

# ---- node only (balance_estimators/nodes/tracking_node.py) -----------------------------
# Keys of the ROS node that IkParameters does not have, in a second section for the same node
# ("/**/tracking_node": rcl's wildcard for the node in any namespace) so that
# IkParameters.from_yaml, which reads the "tracking_node:" section, never sees them.
/**/tracking_node:
  ros__parameters:
    root_body: "pelvis"
    feet:
      left: "left_foot"           # sole bodies (MJCF body = Pinocchio frame)
      right: "right_foot"
    input:
      max_skew: 0.005             # s, largest |stamp(targets) - stamp(robot state)| accepted
    feedforward: true             # static gravity torques at the commanded posture
    support_error: "single_support"  # measured pose error of loaded feet: single_support | always | never
    adaptive_height_priority: false  # COM height at IK level 2 in single support
