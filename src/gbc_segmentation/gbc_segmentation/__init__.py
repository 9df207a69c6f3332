"""Part segmentation of object meshes at deep concavities (paper section 4.1) and point cloud to mesh reconstruction."""
