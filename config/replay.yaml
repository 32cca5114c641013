bag_replay:
  ros__parameters:
    rate: 1.0
