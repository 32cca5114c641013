bag_recorder:
  ros__parameters:
    output_dir: "bags"
