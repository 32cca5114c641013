# Defaults of gain_optimizer_node (generalized gains service + design optimization action,
# thesis chapter 5); descriptions and ranges are the ParamSpecs in
# balance_estimators/nodes/gain_optimizer_node.py. A request field left empty takes these.
# Every key maps onto balance_estimators.gains.evaluate/optimize:
#   optimize(family, bounds, poses, gain, norm, weights, aggregate, method, seed,
#            max_generations, population, executor, on_generation)
gain_optimizer_node:
  ros__parameters:
    # mechanism family: ip2, ip3, biped3, biped5_2d, biped5_3d, or "model" (model_path)
    family: "biped5_3d"
    model_path: ""                 # MJCF with a free flyer, e.g. sim_bridge/models/biped.xml
    contact_frame: "right_sole"    # stance sole of model_path (the passive contact)
    # objective (eqs. 5.17-5.30): gain with optional direction suffix, induced norm, aggregate
    gain: "Go:xy"                  # Gv Gw Gm Go Gh Gh_iota Gg Gg_iota Gk Gl ... + :x :y :xy
    norm: "2"                      # "1", "2" or "inf"
    aggregate: "mean"              # mean (5.20), min or median
    # key poses when a request leaves them empty
    key_pose_method: "default"     # default (family's set), grid, lhs, step (biped5_2d)
    key_pose_count: 512            # lhs: number of poses; grid: points per joint; step: per step
    key_pose_seed: 0
    # optimizer (a goal's own method / max_generations / population override these when set;
    # its seed is always the goal's)
    method: "differential_evolution"   # or "cma"
    max_generations: 100
    population: 60                 # candidates per generation (0: method default)
    polish: true                   # bounded L-BFGS-B + exact bound snap at the end
    tolerance: 1.0e-8
    stall_generations: 0           # stop after this many generations without improvement (0: off)
    # parallel evaluation: process (ProcessPoolExecutor), dask (distributed), serial;
    # workers: 1 evaluates in-process. Read-only: changing them needs a restart.
    executor: "process"
    workers: 2
    dask_scheduler_address: ""     # empty: a LocalCluster(n_workers=workers, processes=True)
