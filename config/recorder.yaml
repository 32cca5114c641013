# bag_recorder: records the balance topics into an MCAP bag in rosbag2's layout
# (balance_estimators.bags.BagRecorder: <output_dir>/<prefix>_<date>/ with metadata.yaml
# v9 and <name>_0.mcap, zstd chunks). The node subscribes raw and forwards the CDR bytes.
bag_recorder:
  ros__parameters:
    output_dir: "bags"             # directory in which bag directories are created
    bag_prefix: "balance"          # bag directory name: <bag_prefix>_<YYYY_MM_DD-HH_MM_SS>
    topics:                        # recorded topics (types from balance_estimators.bags.TOPIC_TYPES)
      - "/clock"
      - "/joint_states"
      - "/base_odom"
      - "/foot_contacts"
      - "/sim/push"
      - "/balance/estimate"
      - "/balance/estimate_walking"  # the points gait_node steps onto while walking
      - "/balance/markers"
      - "/gait/targets"
    compression: true              # zstd chunk compression (MCAP storage option)
    robot_model: "biped"           # written to metadata.yaml custom_data for balance-analyze
    stamp: "receive"               # log time: receive (reception time, as rosbag2) or header (header.stamp)
    queue_depth: 1000              # keep-last depth of each subscription (1 s at 1 kHz)
    discovery_period: 0.1          # s between looks for publishers of topics not subscribed yet
