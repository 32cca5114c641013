# Robot states bundled for `make demo`: the biped on its standing keyframe (both feet flat),
# with the floating base given a velocity as if just pushed (world frame, m/s and rad/s).
model: biped
keyframe: standing
states:
  - {name: "at rest", linear: [0.0, 0.0, 0.0], angular: [0.0, 0.0, 0.0]}
  - {name: "small push +x", linear: [0.15, 0.0, 0.0], angular: [0.0, 0.0, 0.0]}
  - {name: "large push +x", linear: [0.6, 0.0, 0.0], angular: [0.0, 0.0, 0.0]}
  - {name: "large push +y", linear: [0.0, 0.6, 0.0], angular: [0.0, 0.0, 0.0]}
  - {name: "push -x with pitch", linear: [-0.5, 0.0, 0.0], angular: [0.0, -0.8, 0.0]}
  - {name: "push +x+y with yaw", linear: [0.4, 0.4, 0.0], angular: [0.0, 0.0, 1.0]}
