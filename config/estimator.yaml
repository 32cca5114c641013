# Parameters of estimator_node (balance_estimators.suite.config_from_params reads the same keys).
# Units: m, s, rad, m/s^2, N. Lists of points are flat [x, y, z, x, y, z, ...] double arrays
# (ROS 2 parameters cannot hold nested lists).
estimator_node:
  ros__parameters:
    # robot description: bundled model name (sim_bridge/models/<name>.xml) or an MJCF/URDF path
    robot_model: "biped"
    root_body: "pelvis"
    # which balance points to compute; the others are published with status DISABLED
    enabled_estimators: ["icp", "dcm", "fpe", "fpe3d", "gfpe", "sfpe"]
    gravity: 9.81
    feet:
      # the model the sole corners below were measured on: for another robot_model (e.g.
      # model:=humanoid in the launch files, or a humanoid bag in balance-analyze) the soles
      # come from that model's own sole geometry instead ("" = these corners for any model)
      sole_model: "biped"
      left:
        body: "left_foot"
        # sole corners in the foot body frame (biped.xml: box bottom 0.18 m x 0.10 m at z = -0.05)
        sole: [0.11, 0.05, -0.05, -0.07, 0.05, -0.05, -0.07, -0.05, -0.05, 0.11, -0.05, -0.05]
      right:
        body: "right_foot"
        sole: [0.11, 0.05, -0.05, -0.07, 0.05, -0.05, -0.07, -0.05, -0.05, 0.11, -0.05, -0.05]
    contact:
      # a foot counts as in contact above this normal force (N) when only wrenches are known
      min_normal_force: 5.0
    dcm:
      # DCM time constant b (s) in xi = C + b v_C; 0.0 means sqrt(h/g) from the current COM height
      time_constant: 0.0
    ground:
      # "flat" (height), "inclined" (point, normal) or "regions" (flat arrays, see ground.py)
      type: "flat"
      height: 0.0
      point: [0.0, 0.0, 0.0]
      normal: [0.0, 0.0, 1.0]
    fpe:
      # vertical plane of the planar FPE: horizontal normal, fixed in the "world" or yawed with
      # the "base"; (0, 1, 0) is the sagittal x-z plane
      plane_normal: [0.0, 1.0, 0.0]
      plane_frame: "base"
      # bound of the leg angle phi in eq. (2.10), rad, in (0, pi/2)
      phi_max: 1.2
    sfpe:
      # bound of the half leg separation alpha in eq. (4.14), rad, in (0, pi/2)
      alpha_max: 1.2
      # desired final state theta*, omega* (0, 0: COM at rest over the SFPE point)
      final_theta: 0.0
      final_omega: 0.0
      # "measured" (angular momentum about A0: k_A = k_C + (C - A0) x m v_C, projected on e_phi
      # and z) or "thesis" (rigid-body momenta, eqs. 4.1-4.2). Default "measured": eq. (4.2)
      # takes gamma = v_phi / rho, i.e. assumes the body yaws with the COM's azimuth rate about
      # the vertical through A0, so T^gamma >= 1/2 I^gamma_C v_phi^2 / rho^2 diverges as the COM
      # passes beside that vertical in single support (rho -> 0): +24 J of fictitious energy
      # and 0.2-0.3 m jumps of the SFPE point per tick on the biped. The measured momentum
      # keeps T^gamma <= 1/2 m v^2 and is continuous (test_sfpe.py); for a body that does
      # rotate rigidly with the pendulum both forms agree.
      angular_momentum: "measured"
    momentum:
      # single support: "moving" (the thesis: the whole robot's centroidal momentum h_G) or
      # "locked" (h_G - A_G[:, s] v_s: the lifted leg's joints s held still, i.e. the swing leg
      # carried rigidly by the body, the one body the estimators model) or "lateral" (only the
      # sideways part of A_G[:, s] v_s removed, see walking_swing_leg). The published COM
      # velocity stays the whole robot's either way. Measured on the biped (docs/gait_log.md "The
      # swing leg locked"): walking, "locked" removes the SFPE's 10 cm jump at lift-off (the first
      # step lands 0.4 cm off instead of 6 cm) and the mid-swing push grids go 363 -> 374 of
      # 384 (pushes at 0.1 m/s); but walking fast falls (20 s at 0.27-0.355 m/s: 3 of 18 walk
      # it, 18 moving; 10 s sweeps 0.08-0.30 m/s: 50 of 57, falls from 0.26 m/s), and
      # standing the SFPE-stepping grid goes 156 -> 150 of 176. Default "moving".
      swing_leg: "moving"
      # node: a second estimate on /balance/estimate_walking with this swing-leg model ("" =
      # none), the points gait_node steps onto on straight walks; one model, or one per
      # estimator: "<model>,<estimator>=<model>...". "lateral": only the lifted leg's sideways
      # linear momentum is removed (across the stance foot's horizontal heading); its forward
      # swing and angular momentum still count. Measured at 0.1 m/s (docs/gait_log.md "The
      # swing leg locked sideways while walking"): 10.5 N-s pushed 0.03 / 0.06 s into the
      # swing 38 / 38 -> 43 / 43 of 48, mid-swing grids 363 -> 374 of 384, 20 s walks at
      # 0.27-0.355 m/s still 18 of 18 (the ICP walker, gait_node's default). "sfpe=locked"
      # (2026-12-25): the SFPE walker (walk_reference: sfpe) with the leg locked survives 67
      # of those 72 cells (lateral 61), 186 of the grids' 192 (184), and walks 20 s at
      # 0.27-0.355 m/s 1 of 6 times, falling after 9.9 s on average (lateral 0 of 6, 4.3 s;
      # on proxsuite's generic build, 3438ad3: 0 of 6, 8.6 s, the same 67 and 186 cells);
      # standing uses /balance/estimate, so the standing push grids are unchanged.
      walking_swing_leg: "lateral,sfpe=locked"
    # node only (balance_estimators/nodes/estimator_node.py)
    input:
      # largest |stamp(/joint_states) - stamp(/base_odom or /foot_contacts)| accepted, s
      max_skew: 0.005
      # without /foot_contacts: true = estimates invalid, false = assume both feet down
      require_contacts: true
    publish:
      points: true
      markers: true
      markers_every: 50           # MarkerArray costs ≈ 1 ms to build: 20 Hz at 1 kHz input
