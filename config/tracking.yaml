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
    # Torque-level tracking (balance_estimators/control/momentum_qp.py). ik: the IK reference
    # on the PD servos with static feed-forward; qp: joint torques from one QP over joint
    # accelerations and sole contact forces (COP inside the soles, friction pyramid, torque
    # limits), the IK reference as its posture task, servo targets on the predicted motion.
    controller: "qp"
    swing_leg_ik: true            # qp: the swing leg's servo targets are the IK reference (walking sweep 4.4 -> 6.4 s)
    qp:
      friction: 0.7               # friction pyramid coefficient (the simulated floor has 1.0)
      sole_margin: 0.005          # m, contact corners pulled towards the sole centre
      com_kp: 150.0               # 1/s^2, COM acceleration feedback
      com_kd: 25.0                # 1/s
      angular_momentum_kd: 5.0    # 1/s, centroidal angular momentum damping
      contact_kd: 20.0            # 1/s, support sole velocity damping
      foot_kp: 400.0              # 1/s^2, moving sole pose feedback
      foot_kd: 40.0               # 1/s
      pelvis_kp: 150.0            # 1/s^2, pelvis orientation feedback
      pelvis_kd: 25.0             # 1/s
      posture_kp: 100.0           # 1/s^2, joint feedback towards the IK reference
      posture_kd: 20.0            # 1/s
      contact_weight: 100.0       # task weights (rows in m/s^2, rad/s^2)
      com_weight: 10.0
      angular_momentum_weight: 0.1
      foot_weight: 10.0
      pelvis_weight: 1.0
      posture_weight: 0.05
      acceleration_regularization: 1.0e-5
      force_regularization: 1.0e-4
      damping_compensation: true  # add the joints' viscous damping d*qdot to the torques
      eps_abs: 1.0e-11            # ProxQP absolute tolerance
