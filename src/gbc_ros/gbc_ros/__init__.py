"""ROS glue shared by every GBC node: message conversions, the stage node base, node
parameters and RViz markers."""
