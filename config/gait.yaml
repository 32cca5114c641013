# Gait state machine (thesis chapter 3, section 4.3); see balance_estimators/gait/state_machine.py.
gait_node:
  ros__parameters:
    reference: sfpe             # stepping reference: sfpe | fpe3d | icp
    walk_reference: icp         # reference while walking: sfpe | fpe3d | icp | same (QP holds COM height: LIP; sweep 8.3 -> 9.5 s)
    stepping_enabled: true      # false = leaning only
    lean_gain: 5.0              # K of v_C = K (S_bar - S) + v_cmd, 1/s (Fig. 4.6b)
    single_support_gain: 5.0    # K during Push..Drop, 1/s
    max_com_speed: 0.5          # m/s
    max_com_lead: 0.0           # m, |c_target - c| bound; 0 = pure velocity reference
    step_com_lead: 0.04         # m, the same bound from Push to Drop (push grid 20/40 -> 26/40)
    walk_step_com_lead: 0.0     # m, step_com_lead while walking is commanded (QP walking sweep 3.3 -> 4.2 s)
    max_walk_lead: 0.08         # m, |S_bar - S| bound while walking
    max_walk_acceleration: 0.1  # m/s^2, walking velocity follows cmd_vel this fast (sweep 7.3 -> 8.3 s)
    max_height_lead: 0.01       # m, |c_target_z - c_z| bound (no hop back to Stand height)
    single_support_height_lead: 0.0  # m, the same bound upwards in Lift/Swing/Drop (0 = hold or sink)
    continuous_walking: true    # walking: the rear foot steps right after Settle
    walk_start_lead: 0.07       # m, walking from rest: first step once S is this far ahead (0 = when S leaves the polygon; first-step mid-swing grid 98 -> 105 of 128)
    max_lateral_walk_speed: 0.15  # m/s, cmd_vel across the heading is clipped to this (0 = no sideways walking)
    lateral_walk_forward_limit: 0.2  # m/s, the lateral limit is full up to half this forward speed, none at it (0 = no taper)
    walk_lateral_stride_time: 0.7  # s, sideways stride period before two steps (then measured)
    walk_lateral_max_lag: 0.03  # m, sideways: commanded lateral position kept this close to the COM (0.08: first strides 0.3 m wide, fell)
    max_turn_rate: 0.3          # rad/s, cmd_vel angular z clipped to this; walking, the heading turns and each swing foot lands with it (0 = no turning)
    turn_forward_limit: 0.35    # m/s, the turn rate limit is full up to half this forward speed, none at it (0 = no taper; fast turning walks fell)
    turn_step_angle: 0.3        # rad, turning on the spot: the heading at most this far ahead of the feet; turn steps follow (0 = no turning on the spot; 0.5 fell)
    turn_tolerance: 0.05        # rad, a foot this close to the heading needs no turn step
    com_height: 0.0             # m, 0 = height measured at start
    filter_time_constant: 0.02  # s, first-order low-pass on S
    walk_filter_time_constant: 0.02  # s, the same while walking (mid-swing grids 325 -> 332/384 from 0.04; 0: 20 s walks 13/18)
    median_window: 1            # samples, running median before the low-pass (1 = off)
    estimate_timeout: 0.2       # s
    walk_offset: 0.02           # m, tracking point behind S when walking
    walk_lateral_lookahead: 0.08  # s, walking: lateral offset of the step from the stance foot grown by the LIP over this (0.05: 20 s walks 14 -> 18/18; 0.08: mid-swing grids 332 -> 343/384)
    walk_transfer_distance: 0.08  # m, walking from a staggered stance: Push moves S onto the stance foot until within this (0 = off; 11/18 -> 18/18)
    walk_transfer_timeout: 1.0  # s, the longest such Push
    walk_keep_heading: true     # walking: swing feet land with the heading of reset, not the stance foot's (yaw slip tripped the SFPE walker)
    recover_offset: 0.06        # m, tracking point in front of S when recovering/stopping (0.03 → 0.06: forward push survived 8 → 14 N·s)
    max_step_length: 0.32       # m
    walk_stagger_length: 0.19   # m, walking: a step this far ahead of/behind the stance foot (soles 0.18 m) may land nearer its line
    walk_staggered_step_width: 0.04  # m, ... this close to the stance foot's centre line (instead of min_step_width)
    lift_height: 0.03           # m (0.05: walking at 0.15 m/s fell after 4 s, 0.03: 11 steps)
    lift_duration: 0.08         # s
    lift_min_clearance: 0.005   # m, after lift_duration a foot off the ground this high may swing (stretched rear leg)
    walk_keep_push_foot: true   # walking after the first step: Push keeps its foot (TakeStep's re-choice chattered after pushes)
    walk_lifted_shortcut: true  # walking: a pushing foot already lift_min_clearance up swings at once
    walk_quick_settle: true     # walking: Settle ends as soon as a step is needed (no settle_duration)
    walk_pushed_out_distance: 0.0  # m, walking: Drop -> Swing once per step when the tracking point moved this far outward from the Drop target (0 = off; 0.03: late 10.5 N·s cells 38/38 -> 40/42 of 48, grids 363 -> 357/384)
    walk_push_accel: 2.5        # m/s^2, walking: a COM acceleration the contact force does not explain (centroidal: a - ((a_z + g)(c - p) - kdot x z)/h) this large towards the swing foot's side = a push: the foot does not drop yet, a dropping one swings again once per step (0 = off; unpushed walking reads <= 0.75, 10.5 N·s at the torso from 45° 3.6; ICP walker's 10.5 N·s cells pushed 0 / 0.03 / 0.06 s into the swing 24/23/21 -> 24/24/24)
    walk_push_hold: 0.06        # s, walking: a foot swung again from Drop for an observed push stays up this long after the push reads below walk_push_accel (0 = only while it reads above; the SFPE moves out only after a sideways push; SFPE walker's 10.5 N·s cells pushed 0.06 s late 19 -> 21 of 24)
    push_observer_time_constant: 0.01  # s, low-pass on that observer's COM acceleration
    walk_hover_landing: 0.02    # s, walking: a dropping foot still within hover_height of the ground this long after its Drop spline counts as landed (0 = off: waits for contact or drop_timeout; SFPE walker's 10.5 N·s cells from the Swing entry 20 -> 22/24)
    drop_duration: 0.08         # s
    swing_speed: 1.5            # m/s
    walk_inward_swing_speed: 1.0  # m/s, walking: a swing towards the stance foot's side moves across the heading at most this fast on average (0 = no bound; 10.5 N·s mid-swing cells 40 -> 43/48)
    min_swing_duration: 0.1     # s
    walk_min_swing_time: 0.06   # s, walking: least time in Swing before AtFPE drops the foot (a push in the swing can still move it)
    walk_lift_advance: 0.03     # m
    push_timeout: 0.05          # s
    lift_timeout: 0.3           # s
    swing_timeout: 0.6          # s
    drop_timeout: 0.4           # s
    settle_duration: 0.07       # s, also least Lean time while walking (20 s walks at 0.27-0.35 m/s: 13.1 -> 18.3 s)
    settle_timeout: 0.3         # s
    press_depth: 0.005          # m
    abort_margin: 0.02          # m
    step_confirm_time: 0.03     # s, step needed this long before Push (0.01: the push's SFPE transient picked the wrong foot; grid 154 -> 156/176)
    walk_step_confirm_time: 0.01  # s, the same while walking (0.03: 20 s walks 18 -> 13/18)
    use_step_flag: false        # also trust the estimator's unfiltered step_needed flag
    realign_distance: 0.05      # m, standing at rest: a voluntary step restores the reset stance when a foot is this far off it (0 = never)
    realign_delay: 0.5          # s, at rest this long first
    realign_speed: 0.05         # m/s, |v_C| below this counts as at rest
    realign_transfer_margin: 0.02  # m, realigning Push lifts once S is this far inside the stance sole (COP in it, COM at rest)
    realign_timeout: 1.5        # s, the longest realigning Push
    realign_attempts: 3         # realigning Pushes that may time out in a row before giving up until a step changes the stance (0 = no limit)
    realign_swing_speed: 0.8    # m/s, swing_speed of a realigning step (1.5: landed up to 3.7 cm short)
    realign_max_com_speed: 0.2  # m/s, max_com_speed during a realigning step (0.5: the COM sank 8 cm; the IK controller fell)
    # transition thresholds (section 3.2.1)
    tie_tolerance: 0.005        # m
    cop_margin: 0.01            # m
    clearance: 0.02             # m
    at_fpe_distance: 0.03       # m
    flat_tilt: 0.05             # rad
    min_normal_force: 5.0       # N
    walking_speed: 0.02         # m/s
    retarget_distance: 0.02     # m
    pushed_away_distance: 0.15  # m
    min_step_width: 0.12        # m
    crossing_margin: 0.02       # m
    ground_height: 0.0          # m
    step_margin: 0.01           # m, S this far outside the support polygon needs a step
    hover_height: 0.01          # m, standing: a foot this close to the ground counts for that polygon (grid 120 -> 132/144); walking: see walk_hover_landing
    walk_bounce_height: 0.01    # m, walking: the foot that landed last, this close to the ground, bounced (not chosen again for being in the air)

# ---- node only (balance_estimators/nodes/gait_node.py) ---------------------------------
# Keys of the ROS node that GaitParameters does not have. They sit in a second section for the
# same node ("/**/gait_node" is rcl's wildcard for gait_node in any namespace) so that
# GaitParameters.from_yaml, which reads the "gait_node:" section and rejects unknown keys,
# never sees them.
/**/gait_node:
  ros__parameters:
    robot_model: "biped"        # bundled model name or MJCF path (sole geometry, kinematics)
    root_body: "pelvis"
    feet:
      left: "left_foot"         # sole bodies (MJCF body = Pinocchio frame)
      right: "right_foot"
    input:
      max_skew: 0.005           # s, largest |stamp(estimate) - stamp(robot state)| accepted
      # pair each /balance/estimate with the /balance/estimate_walking of the same stamp (the
      # estimator's momentum.walking_swing_leg points) and step onto those while a straight
      # walk is commanded (sideways at most walking_speed); false, or while none has
      # arrived: /balance/estimate throughout
      walking_estimate: true
