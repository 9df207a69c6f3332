# One segment of an object.
int32 label                  # the value of face_labels on this part's faces
uint32 face_count            # number of faces labelled with this part
float64 area                 # m^2
bool has_superquadric        # false until the superquadric stage has run
Superquadric superquadric    # valid when has_superquadric
float64 handle_score         # classifier score in [0, 1]; NaN until the handle stage has run
