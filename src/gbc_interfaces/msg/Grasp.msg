# An n-finger grasp on an object's handle. Field names follow moveit_msgs/Grasp where the
# meaning is the same (grasp_pose, grasp_quality), so a robot stack can map it.
std_msgs/Header header
string object_id
Status status
int32 handle_part              # label of the part grasped (see SegmentedObject.face_labels)
Contact[] contacts
float64 friction_coefficient   # Coulomb mu
uint32 cone_edges              # edges of the linearised friction cone
bool force_closure             # verified with the exact LP / convex-hull test
float64 basis_quality          # the paper's Q (eq. 7) of the certifying wrench basis
float64 epsilon                # Ferrari-Canny L1 quality; -1 when not force-closure
float64 grasp_quality          # what to rank by (= epsilon), as moveit_msgs/Grasp
string hand_name               # empty: a free-floating point-contact hand
geometry_msgs/PoseStamped grasp_pose   # hand pose (contact centroid frame until hand kinematics exist)
string[] joint_names           # filled once hand kinematics exist
float64[] joint_positions
