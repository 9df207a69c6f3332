# An object split into parts, filled in stage by stage (segmentation, superquadric, handle).
int32 NO_HANDLE = -1         # handle_part before the handle stage, or on failure

std_msgs/Header header       # copied from the input mesh
string object_id             # copied from the input mesh
ObjectMesh mesh              # the input mesh
int32[] face_labels          # part label of each face, in mesh triangle order
Part[] parts                 # one per label, in label order
int32 handle_part            # label of the chosen handle, NO_HANDLE before the handle stage
# A one-view mesh (mesh.one_view): its hidden side, completed by its parts' fits (the
# superquadric stage's), grasped only when the seen side gives no grasp.
bool has_hidden_side             # the superquadric stage completed it (possibly with no face)
float32[] hidden_side_vertices   # x0 y0 z0 x1 ... (metres, in header.frame_id)
uint32[] hidden_side_triangles   # i0 j0 k0 ... into hidden_side_vertices
int32[] hidden_side_labels       # the part of each of those triangles
int32[] refuted_parts            # parts whose fits cross seen free space: not completed
Status status                # success or the failure of the stage that produced it
