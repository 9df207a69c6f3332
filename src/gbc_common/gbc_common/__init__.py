"""Shared data model, parameters, mesh I/O, message conversions and the procedural object
library of GBC."""
