# Outcome carried by every output, so that each input yields exactly one output.
uint8 OK = 0                   # success
uint8 INVALID_INPUT = 1        # empty mesh, NaN coordinates, out-of-range indices, ...
uint8 DEGENERATE_GEOMETRY = 2  # coplanar/collinear points, zero-area part, ...
uint8 INVALID_PARAMETER = 3    # a parameter outside its documented range
uint8 NO_HANDLE = 4            # no part could be chosen as handle
uint8 NO_FORCE_CLOSURE = 5     # no force-closure grasp found within the time budget
uint8 TIMEOUT = 6              # the request's time budget ran out
uint8 UPSTREAM_FAILURE = 7     # a failure message was handed to a stage (nodes pass failures on with their own code)
uint8 INTERNAL_ERROR = 8       # a bug: please report it
uint8 OVERLOADED = 9           # the stage's input queue was full; the input was not processed
uint8 HAND_UNREACHABLE = 10    # force-closure contacts exist, but the hand's fingers reach none of them
uint8 HAND_COLLISION = 11      # the hand reaches contacts only with a link in the object (or itself)
uint8 HAND_APERTURE = 12       # a parallel jaw: the part is wider than the jaw opens (or no antipodal pair)
uint8 CANCELED = 13            # the caller cancelled the goal (action); the work stopped
uint8 NODE_DIED = 14           # the node holding the input died (or was down when it was sent); answered for it by
                               # the pipeline's watchdog, or by a service client whose server vanished

bool success                   # false: the output carries only header, object id and this status
                               # (a message whose code is OK, the default, counts as success)
uint8 code                     # one of the constants above
string message                 # human-readable; names the problem on failure
StageTiming[] timings          # per-stage wall times accumulated along the pipeline
string stage                   # on failure: the stage that failed, carried unchanged to the end
