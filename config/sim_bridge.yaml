# Parameters of the sim_bridge node and of sim_bridge.Simulation (ROS 2 parameter file).
# Units: s, N, N·m/rad (kp), N·m·s/rad (kd).
sim_bridge:
  ros__parameters:
    model: "biped"              # bundled model (biped, humanoid) or an MJCF path
    keyframe: "standing"        # reset keyframe; "" = the model's qpos0
    timestep: 0.001             # physics step, s (1 kHz)
    pacing: "realtime"          # lockstep | fast | realtime
    real_time_factor: 1.0       # sim seconds per wall second under realtime pacing
    viewer: false               # MuJoCo viewer; only opens when a display exists
    contact_threshold: 1.0      # minimum foot normal force for in_contact, N
    feet: ["left_foot", "right_foot"]
    push_script: ""             # YAML file with a list of {time, body, force, point, duration}
    # ROS node only (sim_bridge.node): publication, lockstep and loop settings
    publish_every: 1            # sensor topics + /clock every N physics steps (1 = 1 kHz)
    lockstep_steps_per_command: 0  # lockstep: steps per /joint_commands message (0 = only /sim/step; <= max_step_request)
    max_step_request: 10000     # most steps one /sim/step request may take (10 s at 1 kHz)
    sensor_qos_depth: 50        # KEEP_LAST depth of the reliable sensor topics and /joint_commands
    loop_period: 0.002          # stepping timer period (realtime) / wall time per batch (fast), s
    status_period: 0.2          # /sim/status period, wall s
    # PD servo gains per model and joint group; a joint takes the longest group name its
    # name contains (e.g. ankle_yaw before ankle). servo.default serves other models.
    # biped damping (2026-12-13): kd 6/8/5/2 -> 15/15/10/5 took the swing leg from
    # zeta ~0.3 (a 5 cm lag and overshoot behind a 2 m/s swing target) towards critical
    # damping; walking sweep (scripts/walk_sweep.py) mean time to fall 2.95 s -> 4.6-4.8 s,
    # standing push campaign unchanged within one impulse step.
    servo:
      biped:
        hip: {kp: 300.0, kd: 15.0}
        knee: {kp: 400.0, kd: 15.0}
        ankle: {kp: 300.0, kd: 10.0}
        ankle_yaw: {kp: 100.0, kd: 5.0}
      humanoid:                 # kd x2.5 (2026-12-13, as the biped's: zeta ~0.3 before)
        hip: {kp: 1500.0, kd: 75.0}
        knee: {kp: 2000.0, kd: 100.0}
        ankle: {kp: 1500.0, kd: 60.0}
        ankle_yaw: {kp: 400.0, kd: 20.0}
        waist: {kp: 1000.0, kd: 20.0}
        neck: {kp: 50.0, kd: 1.0}
        shoulder: {kp: 200.0, kd: 4.0}
        elbow: {kp: 150.0, kd: 3.0}
      default:
        hip: {kp: 300.0, kd: 6.0}
        knee: {kp: 400.0, kd: 8.0}
        ankle: {kp: 300.0, kd: 5.0}
