# An n-finger grasp on an object's handle. Field names follow moveit_msgs/Grasp where the
# meaning is the same (grasp_pose, grasp_quality), so a robot stack can map it.
std_msgs/Header header       # stamp and frame of the source (scanner or caller), copied downstream
string object_id               # copied from the input mesh
Status status                  # success, or why no grasp was produced
int32 handle_part              # label of the part grasped (see SegmentedObject.face_labels)
Contact[] contacts             # one per finger, finger order
float64 friction_coefficient   # Coulomb mu
uint32 cone_edges              # edges of the linearised friction cone
bool force_closure             # verified with the exact LP / convex-hull test
float64 basis_quality          # the paper's Q (eq. 7) of the certifying wrench basis
float64 epsilon                # Ferrari-Canny L1 quality; -1 when not force-closure
float64 grasp_quality          # what to rank by (= epsilon), as moveit_msgs/Grasp
string hand_name               # empty: a free-floating point-contact hand
geometry_msgs/PoseStamped grasp_pose   # hand pose (contact centroid frame until hand kinematics exist)
string[] joint_names           # filled once hand kinematics exist
float64[] joint_positions      # rad or m, one per joint_names entry
