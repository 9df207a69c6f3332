"""Neural-network choice of the natural grasping component (handle) of an object (paper section 5)."""
