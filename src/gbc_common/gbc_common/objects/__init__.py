"""Procedural object library (placeholder docstring, completed below)."""
