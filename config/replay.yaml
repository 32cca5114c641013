# bag_replay: replays an MCAP bag with its original timing (balance_estimators.bags.BagReplay).
bag_replay:
  ros__parameters:
    rate: 1.0                      # playback rate factor (> 0)
    bag: ""                        # bag directory or .mcap file to play
    start_offset: 0.0              # s skipped at the start of the bag
    clock: "auto"                  # /clock: auto (from the bag, else generated), always, never
    clock_rate: 100.0              # Hz of generated /clock messages
    loop: false                    # start again at the end
    topics: ["*"]                  # replayed topics; ["*"] = every topic of the bag
    delay: 0.0                     # s before the first message, from the subscriber match (else from start)
    wait_for_subscribers: false    # hold playback until every replayed topic but /clock has a subscriber
    exit_at_end: true              # shut down (exit 0) after the last message is acknowledged
    qos_depth: 1000                # keep-last depth of the reliable publishers
