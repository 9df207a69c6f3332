# A fingertip contact on the object surface.
geometry_msgs/Point position    # on the object surface (m, in the header.frame_id of the grasp)
geometry_msgs/Vector3 normal   # outward unit surface normal at the contact
uint32 finger                  # finger index, 0..n-1
int32 face                     # index of the mesh triangle the contact lies on
bool seen                      # on surface the sensor saw; false: on a fitted superquadric completing a one-view object's hidden side (face then indexes the completed mesh)
