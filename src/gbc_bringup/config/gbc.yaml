# GBC parameters. One `/**` section: every node of the suite and the full-grasp service
# read the same stage.parameter names, so the topic pipeline and the service compute the
# same result for the same input. Every parameter, its range and meaning:
# `ros2 param describe <node> <name>`, or the tables of docs/parameters.md.
/**:
  ros__parameters:
    segmentation:
      radius_fraction: 0.04
    superquadric:
      seed: 0
    handle:
      seed: 0
    grasp:
      fingers: 4
      friction_coefficient: 0.5
      cone_edges: 8
      time_budget: 5.0
      # Latency over polish for the suite: rank 8 certified grasps, refine the best 2
      # (the library default, 32 / 4, is what `gbc grasp` uses offline).
      grasps_to_rank: 8
      grasps_to_refine: 2
      seed: 0
    cloud_to_mesh:
      seed: 0
