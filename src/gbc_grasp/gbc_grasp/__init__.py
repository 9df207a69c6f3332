"""n-finger force-closure grasp synthesis on the handle with the paper's sufficient condition (section 6)."""
