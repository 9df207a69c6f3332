"""Composition root of GBC: the gbc command line, the offline pipeline, the full-grasp
service, the suite launcher, bags, launch files, parameters and RViz config."""
