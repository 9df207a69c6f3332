# What a pipeline stage node did with an input (topic gbc/progress, read by the watchdog).
# The watchdog answers on gbc/grasp for inputs a dead stage swallowed: taken by a node whose
# heartbeats stopped, or sent on while no node of the next stage took them.
uint8 ALIVE = 0      # heartbeat, every node.heartbeat_period seconds (object_id empty)
uint8 TAKEN = 1      # the node took the input off its topic (queued for processing)
uint8 ANSWERED = 2   # the node published its answer to the input
uint8 DROPPED = 3    # the node dropped the input, a repeat of one it took (that one has its answer)

std_msgs/Header header   # the input's header: stamp and frame_id, with object_id, identify it (ALIVE: now)
string object_id         # the input's object id
string stage             # cloud_to_mesh, segmentation, superquadric, handle, grasp
string instance          # unique to the node's process: a restarted node has a new one
uint8 event              # one of the constants above
