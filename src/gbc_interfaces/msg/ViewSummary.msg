# What became of one depth view (topic gbc/view/summary): the objects on its table, each
# published on gbc/mesh as <view_id>/object_<k> and answered on gbc/grasp like any mesh.
# One summary per view, whatever happened; a failure means no object of it was published,
# except NODE_DIED (the watchdog's, the node died holding the view): object_ids then names
# those it published before it died, each answered on gbc/grasp.
std_msgs/Header header   # the view's: its frame (the camera's optical frame, or a cloud's frame with a camera pose) and stamp
string view_id           # view_<sec>_<nanosec> of the stamp
string[] object_ids      # the objects published, left to right in the image
float64[4] plane         # the table, a x + b y + c z + d = 0 in header.frame_id, normal towards the camera; all 0: none found
uint32 table_points      # readings on (or under) the table, dropped
Status status            # OK, or why the view gave no object (bad image, no CameraInfo yet, ...)
