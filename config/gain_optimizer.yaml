gain_optimizer_node:
  ros__parameters:
    method: "differential_evolution"
