# An object split into parts, filled in stage by stage (segmentation, superquadric, handle).
int32 NO_HANDLE = -1         # handle_part before the handle stage, or on failure

std_msgs/Header header       # copied from the input mesh
string object_id             # copied from the input mesh
ObjectMesh mesh              # the input mesh
int32[] face_labels          # part label of each face, in mesh triangle order
Part[] parts                 # one per label, in label order
int32 handle_part            # label of the chosen handle, NO_HANDLE before the handle stage
Status status                # success or the failure of the stage that produced it
