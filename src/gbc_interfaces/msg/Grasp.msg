# One grasp on an object's handle. The executable fields are shaped field for field like
# moveit_msgs/Grasp (id, pre_grasp_posture, grasp_posture, grasp_pose, grasp_quality,
# pre_grasp_approach, post_grasp_retreat, max_contact_force), so an adapter copies them
# (gbc_tools.moveit.to_moveit_grasp). Every pose and direction is in header.frame_id.
std_msgs/Header header       # stamp and frame of the source (scanner or caller), copied downstream
string object_id               # copied from the input mesh
Status status                  # success, or why no grasp was produced
string id                      # unique among the grasps of one answer ("<object_id>/<rank>")
int32 handle_part              # label of the part grasped (see SegmentedObject.face_labels)
string hand_name               # the hand; "none": free-floating point contacts (no posture)
Contact[] contacts             # one per finger, finger order; in header.frame_id
string contact_model           # "hard" point contacts with friction, or "soft" (pads with torsional friction)
float64 friction_coefficient   # Coulomb mu
uint32 cone_edges              # edges of the linearised friction cone
bool force_closure             # verified with the exact LP test
float64 basis_quality          # the paper's Q (eq. 7) of the certifying wrench basis
float64 epsilon                # Ferrari-Canny L1 quality; -1 when not force-closure
float64 grasp_quality          # what to rank by, as moveit_msgs/Grasp: epsilon times the share of the object's weight the hand's force holds, or with validation the simulated held share in [0, 1]
# With a hand: the wrist (the hand's wrist_link, MoveIt's end-effector parent link) pose in
# header.frame_id. With hand "none": the contact centroid, identity orientation.
geometry_msgs/PoseStamped grasp_pose   # wrist pose (hand) or contact centroid (hand "none"), in header.frame_id
trajectory_msgs/JointTrajectory pre_grasp_posture   # the actuated joints before closing: a jaw fully open, a multi-finger hand pre-shaped (pads backed off their contacts); one point at time_from_start 1 s; no points with hand "none"
trajectory_msgs/JointTrajectory grasp_posture       # closed on the contacts (pads on them), one point at 1 s
GripperTranslation pre_grasp_approach    # direction the wrist moves to reach grasp_pose
GripperTranslation post_grasp_retreat    # direction it moves away after closing
float32 max_contact_force      # N: the squeeze to command: twice the largest finger force the LP's force solution needs to hold the object's weight in any of six directions (capped by the hand, at least 1 N); 0 with no hand
