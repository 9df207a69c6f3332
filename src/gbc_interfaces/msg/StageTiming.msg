# Wall time one pipeline stage took for one object.
string stage      # segmentation, superquadric, handle, grasp, cloud_to_mesh, service, total
float64 seconds   # wall time
