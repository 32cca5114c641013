tracking_node:
  ros__parameters:
    robot_model: "biped"
