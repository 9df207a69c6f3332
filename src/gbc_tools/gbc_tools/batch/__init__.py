"""Grasp databases at scale: plan (and optionally simulate) every object of a folder or
manifest, one Ray task per object, into a resumable Parquet table (`gbc batch`)."""
