# A triangle mesh of one object. Bulk geometry as flat arrays (fast in rclpy).
std_msgs/Header header       # stamp and frame of the source (scanner or caller), copied downstream
string object_id       # stable id carried through every derived message
float32[] vertices     # x0 y0 z0 x1 y1 z1 ...  (metres, in header.frame_id)
uint32[] triangles     # i0 j0 k0 i1 j1 k1 ...  (counter-clockwise seen from outside)
Status status          # success=false when this mesh could not be produced (e.g. from a cloud)
bool one_view          # true: the mesh is the one side a depth camera saw, from viewpoint
geometry_msgs/Point viewpoint  # that camera's optical centre, in header.frame_id (one_view only)
