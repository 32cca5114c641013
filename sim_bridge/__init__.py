"""MuJoCo simulation of the bundled bipeds: models, an in-process lockstep API, a ROS 2 node."""
